# KubeRay RayJob: regenerate the training shards on a fresh Ray cluster, then tear it down.
apiVersion: ray.io/v1
kind: RayJob
metadata:
  name: rocnet-datagen
spec:
  entrypoint: >-
    rocnet datagen --source modelnet_h5 /data/modelnet40_ply_hdf5_2048
    --out /data/shards/train protocols.partial_noise=1 pairs_per_shape=8
  shutdownAfterJobFinishes: true
  ttlSecondsAfterFinished: 600
  runtimeEnvYAML: |
    env_vars:
      RAY_USAGE_STATS_ENABLED: "0"
  rayClusterSpec:
    rayVersion: "2.61.0"
    authOptions: {mode: token, secretName: rocnet-ray-auth}  # RAY_AUTH_MODE/TOKEN on every pod
    headGroupSpec:
      # The operator and the job submitter reach the dashboard through the head Service:
      # bound on the pod network, behind the token and networkpolicy.yaml.
      rayStartParams: {dashboard-host: "0.0.0.0", num-cpus: "0"}
      template:
        spec:
          containers:
            - name: ray-head
              image: registry.example.com/rocnet:0.1.0
              volumeMounts:               # the driver checks and reads the source here
                - {name: data, mountPath: /data}
          volumes:
            - name: data
              persistentVolumeClaim: {claimName: rocnet-data}
    workerGroupSpecs:
      - groupName: cpu
        replicas: 8
        minReplicas: 8  # required by the ray.io/v1 RayJob schema; a job's cluster is fixed
        maxReplicas: 8
        rayStartParams: {}
        template:
          spec:
            containers:
              - name: ray-worker
                image: registry.example.com/rocnet:0.1.0
                volumeMounts:
                  - {name: data, mountPath: /data}
            volumes:
              - name: data
                persistentVolumeClaim: {claimName: rocnet-data}
