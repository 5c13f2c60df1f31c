apiVersion: apps/v1
kind: Deployment
metadata:
  name: orbitlab
  labels:
    app.kubernetes.io/name: orbitlab
    app.kubernetes.io/component: server
spec:
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: orbitlab
      app.kubernetes.io/component: server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      # A new replica is ready before an old one drains: the queue never loses its workers.
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: orbitlab
        app.kubernetes.io/component: server
    spec:
      # drain-timeout-s (60) for running jobs to finish, then they go back to the queue; the
      # rest is margin for the listeners and the store to close.
      terminationGracePeriodSeconds: 90
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: orbitlab-server
          image: orbitlab
          args:
            - --config=/etc/orbitlab/config/orbitlab.conf
            - --replica-name=$(POD_NAME)
            - --store-password-file=/etc/orbitlab/db/password
            - --tokens=/etc/orbitlab/tokens/tokens.json
          env:
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: grpc
              containerPort: 50051
              protocol: TCP
          # Liveness never depends on the database; readiness stays up while a shared store is
          # away (every replica would leave the Service) and goes down while a replica drains.
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 2
            failureThreshold: 45  # the server waits up to 60 s for its database at start
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          resources:
            requests:
              cpu: "2"
              memory: 512Mi
            limits:
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/orbitlab/config
              readOnly: true
            - name: db-credentials
              mountPath: /etc/orbitlab/db
              readOnly: true
            - name: tokens
              mountPath: /etc/orbitlab/tokens
              readOnly: true
            - name: data  # --data-dir: ports.json (the store itself is PostgreSQL)
              mountPath: /var/lib/orbitlab
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: config
          configMap:
            name: orbitlab-config
        - name: db-credentials
          secret:
            secretName: orbitlab-db-credentials
            items:
              - key: password
                path: password
        - name: tokens
          secret:
            secretName: orbitlab-tokens
        - name: data
          emptyDir:
            sizeLimit: 64Mi
        - name: tmp
          emptyDir:
            sizeLimit: 64Mi
