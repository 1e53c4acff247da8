# Kubeflow Training Operator: elastic DDP training, as the operator's own elastic examples set it
# up: Worker replicas only (no Master), c10d rendezvous. The operator gives each pod the PET_*
# variables (nnodes, rendezvous endpoint, ids) that torchrun reads; 2 to 4 pods of 8 GPUs.
apiVersion: kubeflow.org/v1
kind: PyTorchJob
metadata:
  name: rocnet-train
spec:
  elasticPolicy:
    rdzvBackend: c10d
    minReplicas: 2
    maxReplicas: 4
    maxRestarts: 3
  pytorchReplicaSpecs:
    Worker:
      replicas: 2
      restartPolicy: OnFailure
      template:
        spec:
          containers:
            - name: pytorch
              image: registry.example.com/rocnet:0.1.0-cuda   # Dockerfile, BASE=pytorch CUDA
              command: ["python", "-m", "torch.distributed.run", "--nproc-per-node=8",
                        "-m", "pipelines.train", "--config", "/config/train.yaml", "--resume"]
              env:
                - {name: MLFLOW_TRACKING_URI, value: "http://mlflow.mlflow.svc:5000"}
                - {name: MLFLOW_DISABLE_TELEMETRY, value: "true"}
                - {name: OMP_NUM_THREADS, value: "8"}
                - {name: TORCH_NCCL_ASYNC_ERROR_HANDLING, value: "1"}
                - {name: ROCNET_DIST_TIMEOUT, value: "600"}   # s to form the group / per collective
              resources:
                limits: {nvidia.com/gpu: 8}
              volumeMounts:
                - {name: config, mountPath: /config}
                - {name: data, mountPath: /data}
          volumes:
            - name: config
              configMap: {name: rocnet-train-config}
            - name: data
              persistentVolumeClaim: {claimName: rocnet-data}
