# Rollout workers: stateless, scale freely (kubectl scale deployment/rmarl-actor --replicas=N).
# Each pod derives its actor id from its hostname (the pod name), so no per-replica flags;
# replicas share the actors' token and certificate, which prove the role only.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: rmarl-actor
  labels:
    app.kubernetes.io/name: rmarl
    app.kubernetes.io/component: actor
spec:
  replicas: 4
  selector:
    matchLabels:
      app.kubernetes.io/name: rmarl
      app.kubernetes.io/component: actor
  template:
    metadata:
      labels:
        app.kubernetes.io/name: rmarl
        app.kubernetes.io/component: actor
    spec:
      terminationGracePeriodSeconds: 60  # SIGTERM: the actor flushes unacked chunks.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      containers:
        - name: actor
          image: rmarl:latest
          imagePullPolicy: IfNotPresent
          command: ["rmarl-actor"]
          args:
            - --config=/etc/rmarl/simple_spread.textproto
            - --replay=rmarl-replay:50051
            - --learner=rmarl-learner:50052
            - --tls_cert=/run/secrets/rmarl/rmarl_actor_cert
            - --tls_key=/run/secrets/rmarl/rmarl_actor_key
            - --tls_ca=/run/secrets/rmarl/rmarl_ca
            - --token_file=/run/secrets/rmarl/rmarl_actor_token
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              cpu: "1"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/rmarl
              readOnly: true
            - name: credentials
              mountPath: /run/secrets/rmarl
              readOnly: true
      volumes:
        - name: credentials
          secret:
            secretName: rmarl-actor-credentials
            defaultMode: 0400
        - name: config
          configMap:
            name: rmarl-config
