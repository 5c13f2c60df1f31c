# The store on a PostgreSQL cluster run by the CloudNativePG operator (installed separately):
# three instances; the `orbitlab-db-rw` Service reaches the primary, and the operator keeps the
# application user's password in the Secret `orbitlab-db-app`, which the replicas read.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../../base
  - cluster.yaml
patches:
  - target:
      kind: Deployment
      name: orbitlab
    patch: |-
      - op: replace
        path: /spec/template/spec/volumes/1/secret/secretName
        value: orbitlab-db-app
