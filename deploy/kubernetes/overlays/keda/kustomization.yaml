# Replicas follow the queue: KEDA's PostgreSQL scaler counts queued and running jobs with one
# SQL query (no metrics adapter) and keeps about `targetQueryValue` jobs per replica.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../cloudnative-pg
  - scaledobject.yaml
