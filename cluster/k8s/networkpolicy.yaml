# Who may reach the Ray pods (raycluster.yaml and the RayJobs' clusters): other Ray pods (KubeRay
# labels the head and worker pods it makes with ray.io/cluster), the pods of Kubernetes Jobs in
# this namespace (a RayJob's submitter is one), and the KubeRay operator's namespace. Nothing
# else reaches them, whatever it holds; the token guards what does.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: rocnet-ray
spec:
  podSelector:
    matchExpressions:
      - {key: ray.io/cluster, operator: Exists}
  policyTypes: [Ingress]
  ingress:
    - from:
        - podSelector:
            matchExpressions:
              - {key: ray.io/cluster, operator: Exists}   # heads and workers
        - podSelector:
            matchExpressions:
              - {key: batch.kubernetes.io/job-name, operator: Exists}  # submitter Jobs
        - namespaceSelector:
            matchLabels: {kubernetes.io/metadata.name: kuberay-operator}
