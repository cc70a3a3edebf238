# kubectl apply -k deploy/k8s   (see README.md). Add `namespace: NAME` here to deploy into one,
# and an `images:` entry to point rmarl:latest at your registry.
# The credentials are generated, never committed: first run
#   scripts/make-certs.sh deploy/k8s/credentials --actors 4 [--hosts "rmarl-replay.NAMESPACE.svc ..."]
# Each component's Secret holds only what that component needs; each actor has its own
# (deploy/k8s/update-actors.sh N writes them and actor.yaml).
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
  # BEGIN actors (update-actors.sh)
  - name: rmarl-actor-1-credentials
    files:
      - rmarl_ca=credentials/ca.pem
      - rmarl_actor_cert=credentials/actor-1.pem
      - rmarl_actor_key=credentials/actor-1.key
      - rmarl_actor_token=credentials/actor-1.token
  - name: rmarl-actor-2-credentials
    files:
      - rmarl_ca=credentials/ca.pem
      - rmarl_actor_cert=credentials/actor-2.pem
      - rmarl_actor_key=credentials/actor-2.key
      - rmarl_actor_token=credentials/actor-2.token
  - name: rmarl-actor-3-credentials
    files:
      - rmarl_ca=credentials/ca.pem
      - rmarl_actor_cert=credentials/actor-3.pem
      - rmarl_actor_key=credentials/actor-3.key
      - rmarl_actor_token=credentials/actor-3.token
  - name: rmarl-actor-4-credentials
    files:
      - rmarl_ca=credentials/ca.pem
      - rmarl_actor_cert=credentials/actor-4.pem
      - rmarl_actor_key=credentials/actor-4.key
      - rmarl_actor_token=credentials/actor-4.token
  # END actors
