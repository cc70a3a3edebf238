# Central learner: one pod; checkpoints into its run dir /data/learner on the PVC
# rmarl-learner-data. Recreate, not RollingUpdate: never two learners, and the
# ReadWriteOnce volume is released before the new pod mounts it.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: rmarl-learner-data
  labels:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: learner
spec:
  accessModes: ["ReadWriteOnce"]
  resources:
    requests:
      storage: 5Gi
---
# The actors dial rmarl-learner:50052 (weights, registration); rmarlctl status too.
apiVersion: v1
kind: Service
metadata:
  name: rmarl-learner
  labels:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: learner
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: learner
  ports:
    - name: grpc
      port: 50052
      targetPort: grpc
    - name: http
      port: 50062
      targetPort: http
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: rmarl-learner
  labels:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: learner
spec:
  replicas: 1  # Exactly one learner per experiment.
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: rmarl
      app.kubernetes.io/component: learner
  template:
    metadata:
      annotations:  # The usual scrape annotations (the scraper needs the monitor token: README).
        prometheus.io/scrape: "true"
        prometheus.io/scheme: "https"
        prometheus.io/port: "50062"
        prometheus.io/path: "/metrics"
      labels:
        app.kubernetes.io/name: rmarl
        app.kubernetes.io/component: learner
    spec:
      terminationGracePeriodSeconds: 60  # SIGTERM -> checkpoint and exit.
      # Near the replay server: the learner draws each update round with one Sample call, so
      # its rate is bound by the round trip (scripts/netfault-test.sh: ~190 updates/s on one
      # host, ~14 at 50 ms RTT). Same node preferred, same zone at least preferred.
      affinity:
        podAffinity:
          preferredDuringSchedulingIgnoredDuringExecution:
            - weight: 100
              podAffinityTerm:
                topologyKey: topology.kubernetes.io/zone
                labelSelector:
                  matchLabels:
                    app.kubernetes.io/name: rmarl
                    app.kubernetes.io/component: replay
            - weight: 50
              podAffinityTerm:
                topologyKey: kubernetes.io/hostname
                labelSelector:
                  matchLabels:
                    app.kubernetes.io/name: rmarl
                    app.kubernetes.io/component: replay
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: learner
          image: rmarl:latest
          imagePullPolicy: IfNotPresent
          command: ["rmarl-learner"]
          args:
            - --config=/etc/rmarl/simple_spread.textproto
            - --listen=0.0.0.0:50052
            - --replay=rmarl-replay:50051
            - --run_dir=/data/learner
            - --tls_cert=/run/secrets/rmarl/rmarl_learner_cert
            - --tls_key=/run/secrets/rmarl/rmarl_learner_key
            - --tls_ca=/run/secrets/rmarl/rmarl_ca
            - --tokens_file=/run/secrets/rmarl/rmarl_tokens
            - --http_listen=0.0.0.0:50062  # /metrics (HTTPS; monitor token or certificate)
            - --token_file=/run/secrets/rmarl/rmarl_learner_token
            # Agent-parallel update rounds on 2 threads, matching the CPU request below (the
            # container sees the node's cores, so the pool is sized here).
            - --set=learner.threads=2
          ports:
            - name: grpc
              containerPort: 50052
            - name: http
              containerPort: 50062
          # Ready once it answers GetStatus over mutual TLS with a token (an open port is not
          # enough: a broken certificate or tokens file would pass a tcpSocket probe). Not
          # `rmarlctl health`: a learner waiting out a partition or a replay restart must keep
          # serving weights and status (scripts/netfault-test.sh: it resumes within seconds).
          readinessProbe:
            exec:
              command: ["rmarlctl", "status", "--learner=127.0.0.1:50052", "--timeout_s=5",
                        "--tls_cert=/run/secrets/rmarl/rmarl_learner_cert",
                        "--tls_key=/run/secrets/rmarl/rmarl_learner_key",
                        "--tls_ca=/run/secrets/rmarl/rmarl_ca",
                        "--token_file=/run/secrets/rmarl/rmarl_learner_token"]
            periodSeconds: 10
            timeoutSeconds: 10
          # Training itself, not just the port: `rmarlctl health` fails when no update came for
          # limits.stall_timeout_s while the replay server holds data, or after divergence.
          livenessProbe:
            exec:
              # With the learner's own credential (GetStatus: admin, monitor and the learner).
              command: ["rmarlctl", "health", "--learner=127.0.0.1:50052", "--timeout_s=5",
                        "--tls_cert=/run/secrets/rmarl/rmarl_learner_cert",
                        "--tls_key=/run/secrets/rmarl/rmarl_learner_key",
                        "--tls_ca=/run/secrets/rmarl/rmarl_ca",
                        "--token_file=/run/secrets/rmarl/rmarl_learner_token"]
            initialDelaySeconds: 120
            periodSeconds: 30
            timeoutSeconds: 10
            failureThreshold: 4
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              cpu: "2"
              memory: 4Gi
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /data
            - name: config
              mountPath: /etc/rmarl
              readOnly: true
            - name: credentials
              mountPath: /run/secrets/rmarl
              readOnly: true
      volumes:
        - name: credentials
          secret:
            secretName: rmarl-learner-credentials
            defaultMode: 0400
        - name: data
          persistentVolumeClaim:
            claimName: rmarl-learner-data
        - name: config
          configMap:
            name: rmarl-config
