# KubeRay RayJob: evaluate the @candidate model against the classical baselines on the test
# shards, promote it to @champion if it wins, then tear the Ray cluster down. The tracking
# server (cluster/mlflow/server.sh) holds the registry; its URI comes from a secret.
apiVersion: ray.io/v1
kind: RayJob
metadata:
  name: rocnet-evaluate
spec:
  entrypoint: >-
    rocnet evaluate --model models:/rocnet@candidate --data /data/shards/test
    --out /data/reports/rocnet-candidate --promote workers=32
  shutdownAfterJobFinishes: true
  ttlSecondsAfterFinished: 600
  runtimeEnvYAML: |
    env_vars:
      RAY_USAGE_STATS_ENABLED: "0"
      MLFLOW_DISABLE_TELEMETRY: "true"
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
              env:
                - name: MLFLOW_TRACKING_URI
                  valueFrom: {secretKeyRef: {name: mlflow, key: tracking-uri}}
              volumeMounts:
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
                env:
                  - name: MLFLOW_TRACKING_URI
                    valueFrom: {secretKeyRef: {name: mlflow, key: tracking-uri}}
                  - {name: OMP_NUM_THREADS, value: "1"}
                volumeMounts:
                  - {name: data, mountPath: /data}
            volumes:
              - name: data
                persistentVolumeClaim: {claimName: rocnet-data}
