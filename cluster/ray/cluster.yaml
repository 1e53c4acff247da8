# Ray cluster launcher (`ray up cluster/ray/cluster.yaml`): AWS, CPU workers for datagen and
# evaluation. Then: RAY_ADDRESS=auto (on the head) or `ray job submit` from a laptop.
cluster_name: rocnet
max_workers: 16
upscaling_speed: 1.0
idle_timeout_minutes: 10
provider:
  type: aws
  region: eu-west-1
  cache_stopped_nodes: false
auth:
  ssh_user: ubuntu
available_node_types:
  head:
    resources: {CPU: 0}
    node_config:
      InstanceType: m6i.xlarge
      ImageId: ami-0123456789abcdef0   # an image with this repo installed
  cpu_worker:
    min_workers: 0
    max_workers: 16
    resources: {}
    node_config:
      InstanceType: c6i.8xlarge
      ImageId: ami-0123456789abcdef0
head_node_type: head
setup_commands:
  - pip install -e '~/rocnet[pipeline]'
head_start_ray_commands:
  - ray stop
  - RAY_USAGE_STATS_ENABLED=0 ray start --head --port=6379 --dashboard-host=127.0.0.1 --autoscaling-config=~/ray_bootstrap_config.yaml
worker_start_ray_commands:
  - ray stop
  - RAY_USAGE_STATS_ENABLED=0 ray start --address=$RAY_HEAD_IP:6379
