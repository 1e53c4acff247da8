#!/usr/bin/env bash
# The MLflow tracking server: a database backend and an object-store artifact root. It binds
# to 127.0.0.1 unless MLFLOW_HOST says otherwise; put an authenticating proxy in front before
# exposing it, and list the names clients use in --allowed-hosts.
#   MLFLOW_BACKEND=postgresql://mlflow@db/mlflow MLFLOW_ARTIFACTS=s3://bucket/mlflow cluster/mlflow/server.sh
set -euo pipefail
export MLFLOW_DISABLE_TELEMETRY=true
exec mlflow server \
  --host "${MLFLOW_HOST:-127.0.0.1}" --port "${MLFLOW_PORT:-5000}" \
  --backend-store-uri "${MLFLOW_BACKEND:-sqlite:///mlflow.db}" \
  --artifacts-destination "${MLFLOW_ARTIFACTS:-./mlartifacts}" \
  --allowed-hosts "${MLFLOW_ALLOWED_HOSTS:-localhost,127.0.0.1}" \
  --workers "${MLFLOW_WORKERS:-4}"
