#!/usr/bin/env bash
# The MLflow tracking server: a database backend and an object-store artifact root. It binds
# to 127.0.0.1 unless MLFLOW_HOST says otherwise; put an authenticating proxy in front before
# exposing it. MLflow (>= 3.5) checks each request's Host header, port included: by default it
# accepts localhost and private addresses, which serves clients of http://127.0.0.1:PORT. Behind
# a Service or a proxy, list the names clients use, with their ports, in MLFLOW_ALLOWED_HOSTS
# (e.g. "mlflow.ml.svc:5000,mlflow.company.com").
#   MLFLOW_BACKEND=postgresql://mlflow@db/mlflow MLFLOW_ARTIFACTS=s3://bucket/mlflow cluster/mlflow/server.sh
set -euo pipefail
export MLFLOW_DISABLE_TELEMETRY=true
allowed=()
if [ -n "${MLFLOW_ALLOWED_HOSTS:-}" ]; then
  allowed=(--allowed-hosts "$MLFLOW_ALLOWED_HOSTS")
fi
exec mlflow server \
  --host "${MLFLOW_HOST:-127.0.0.1}" --port "${MLFLOW_PORT:-5000}" \
  --backend-store-uri "${MLFLOW_BACKEND:-sqlite:///mlflow.db}" \
  --artifacts-destination "${MLFLOW_ARTIFACTS:-./mlartifacts}" \
  "${allowed[@]}" \
  --workers "${MLFLOW_WORKERS:-4}"
