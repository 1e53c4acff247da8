# Kubeflow Training Operator: DDP training, one master and N workers (torchrun inside each pod).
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
    Master:
      replicas: 1
      restartPolicy: OnFailure
      template: &pod
        spec:
          containers:
            - name: pytorch
              image: registry.example.com/rocnet:latest   # built from this repo, CUDA torch
              command: ["python", "-m", "torch.distributed.run", "--nproc-per-node=8",
                        "pipelines/train.py", "--config", "/config/train.yaml", "--resume"]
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
    Worker:
      replicas: 1
      restartPolicy: OnFailure
      template: *pod
