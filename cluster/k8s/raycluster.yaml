# KubeRay: a long-lived Ray cluster for datagen and evaluation.
# The head listens on the pod network (dashboard-host 0.0.0.0): KubeRay's operator and job
# submitters reach it through its Service. It is protected by Ray's token authentication
# (authOptions: KubeRay sets RAY_AUTH_MODE=token and RAY_AUTH_TOKEN from the Secret on every
# container) and by networkpolicy.yaml (only this cluster's pods and the operator get in). Reach
# the dashboard from outside with `kubectl port-forward`, never a public Service.
apiVersion: ray.io/v1
kind: RayCluster
metadata:
  name: rocnet
spec:
  rayVersion: "2.61.0"
  authOptions:
    mode: token
    secretName: rocnet-ray-auth   # key auth_token; create it with cluster/README.md's command
  headGroupSpec:
    rayStartParams:
      dashboard-host: "0.0.0.0"     # behind the head Service, token and network policy
      num-cpus: "0"                 # the head schedules, workers compute
    template:
      spec:
        containers:
          - name: ray-head
            image: registry.example.com/rocnet:0.1.0   # Dockerfile (cluster/README.md)
            env: &env
              - {name: RAY_USAGE_STATS_ENABLED, value: "0"}
              - {name: MLFLOW_DISABLE_TELEMETRY, value: "true"}
              - {name: MLFLOW_TRACKING_URI, value: "http://mlflow.mlflow.svc:5000"}
            resources:
              limits: {cpu: "4", memory: 16Gi}
            volumeMounts:                 # drivers run here: datagen reads its source in /data
              - {name: data, mountPath: /data}
        volumes:
          - name: data
            persistentVolumeClaim: {claimName: rocnet-data}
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
              image: registry.example.com/rocnet:0.1.0   # Dockerfile (cluster/README.md)
              env: *env
              resources:
                limits: {cpu: "16", memory: 64Gi}
              volumeMounts:
                - {name: data, mountPath: /data}
          volumes:
            - name: data
              persistentVolumeClaim: {claimName: rocnet-data}
