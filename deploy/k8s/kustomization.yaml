# kubectl apply -k deploy/k8s   (see README.md). Add `namespace: NAME` here to deploy into one,
# and an `images:` entry to point rmarl:latest at your registry.
# The credentials are generated, never committed: first run
#   scripts/make-certs.sh deploy/k8s/credentials [--hosts "rmarl-replay.NAMESPACE.svc ..."]
# Each component's Secret holds only what that component needs.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - quota.yaml
  - configmap.yaml
  - networkpolicy.yaml
  - replay.yaml
  - learner.yaml
  - actor.yaml
generatorOptions:
  disableNameSuffixHash: true  # Rotated files: re-apply; the servers re-read them in place.
secretGenerator:
  - name: rmarl-replay-credentials
    files:
      - rmarl_ca=credentials/ca.pem
      - rmarl_tokens=credentials/tokens.txt
      - rmarl_replay_cert=credentials/replay.pem
      - rmarl_replay_key=credentials/replay.key
  - name: rmarl-learner-credentials
    files:
      - rmarl_ca=credentials/ca.pem
      - rmarl_tokens=credentials/tokens.txt
      - rmarl_learner_cert=credentials/learner.pem
      - rmarl_learner_key=credentials/learner.key
      - rmarl_learner_token=credentials/learner.token
  - name: rmarl-actor-credentials
    files:
      - rmarl_ca=credentials/ca.pem
      - rmarl_actor_cert=credentials/actor.pem
      - rmarl_actor_key=credentials/actor.key
      - rmarl_actor_token=credentials/actor.token
