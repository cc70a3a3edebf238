# Replay server: one pod (StatefulSet, so its checkpoint volume follows it across restarts
# and reschedules). Checkpoints go to /data/replay on the PVC data-rmarl-replay-0.
# Headless Service: the StatefulSet's governing service (pod DNS name
# rmarl-replay-0.rmarl-replay-headless).
apiVersion: v1
kind: Service
metadata:
  name: rmarl-replay-headless
  labels:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: replay
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: replay
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
    - name: http
      port: 50061
      targetPort: http
---
# ClusterIP Service the learner and the actors dial: rmarl-replay:50051.
apiVersion: v1
kind: Service
metadata:
  name: rmarl-replay
  labels:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: replay
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: replay
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: rmarl-replay
  labels:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: replay
spec:
  serviceName: rmarl-replay-headless
  replicas: 1  # One table per experiment.
  selector:
    matchLabels:
      app.kubernetes.io/name: rmarl
      app.kubernetes.io/component: replay
  template:
    metadata:
      annotations:  # The usual scrape annotations (the scraper needs the monitor token: README).
        prometheus.io/scrape: "true"
        prometheus.io/scheme: "https"
        prometheus.io/port: "50061"
        prometheus.io/path: "/metrics"
      labels:
        app.kubernetes.io/name: rmarl
        app.kubernetes.io/component: replay
    spec:
      terminationGracePeriodSeconds: 60  # SIGTERM -> final checkpoint before SIGKILL.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001  # Makes the PVC writable by the image's rmarl user.
      containers:
        - name: replay
          image: rmarl:latest
          imagePullPolicy: IfNotPresent
          command: ["rmarl-replay"]
          args:
            - --config=/etc/rmarl/simple_spread.textproto
            - --listen=0.0.0.0:50051
            - --checkpoint_dir=/data/replay
            - --tls_cert=/run/secrets/rmarl/rmarl_replay_cert
            - --tls_key=/run/secrets/rmarl/rmarl_replay_key
            - --tls_ca=/run/secrets/rmarl/rmarl_ca
            - --tokens_file=/run/secrets/rmarl/rmarl_tokens
            - --http_listen=0.0.0.0:50061  # /metrics (HTTPS; monitor token or certificate)
          ports:
            - name: grpc
              containerPort: 50051
            - name: http
              containerPort: 50061
          # Ready once it accepts connections (a large checkpoint may take a while to restore;
          # no liveness probe, so a long checkpoint write is never killed).
          readinessProbe:
            tcpSocket:
              port: grpc
            periodSeconds: 5
          resources:
            # The default table (1e6 transitions) is ~512 MB; checkpoints need little more.
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 2Gi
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
            secretName: rmarl-replay-credentials
            defaultMode: 0400
        - name: config
          configMap:
            name: rmarl-config
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
