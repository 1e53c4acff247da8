# KubeRay: a long-lived Ray cluster for datagen and evaluation. Token authentication stays on
# (Ray >= 2.61 default); the token comes from a Secret, never from the image or a log.
apiVersion: ray.io/v1
kind: RayCluster
metadata:
  name: rocnet
spec:
  rayVersion: "2.61.0"
  headGroupSpec:
    rayStartParams:
      dashboard-host: "127.0.0.1"   # reach it with kubectl port-forward, not a public service
      num-cpus: "0"                 # the head schedules, workers compute
    template:
      spec:
        containers:
          - name: ray-head
            image: registry.example.com/rocnet:latest
            env: &env
              - {name: RAY_USAGE_STATS_ENABLED, value: "0"}
              - {name: MLFLOW_DISABLE_TELEMETRY, value: "true"}
              - {name: MLFLOW_TRACKING_URI, value: "http://mlflow.mlflow.svc:5000"}
              - name: RAY_AUTH_TOKEN
                valueFrom: {secretKeyRef: {name: ray-auth-token, key: token}}
            resources:
              limits: {cpu: "4", memory: 16Gi}
  workerGroupSpecs:
    - groupName: cpu
      replicas: 4
      minReplicas: 1
      maxReplicas: 32
      rayStartParams: {}
      template:
        spec:
          containers:
            - name: ray-worker
              image: registry.example.com/rocnet:latest
              env: *env
              resources:
                limits: {cpu: "16", memory: 64Gi}
              volumeMounts:
                - {name: data, mountPath: /data}
          volumes:
            - name: data
              persistentVolumeClaim: {claimName: rocnet-data}
