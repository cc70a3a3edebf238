#!/usr/bin/python3
"""The MADDPG update round of learner_bench, written in PyTorch-Python, for a same-machine ratio.

Not the peer (shariqiqbal2810/maddpg-pytorch, measured on another VM): this is our
own openai-tf MADDPG round (2x64 ReLU MLPs, Glorot init, Adam lr 0.01, per-tensor clip 0.5,
soft Gumbel-softmax actions, tau 0.01, one batch of 1024 per agent) in plain PyTorch, the way
a Python implementation writes it. Run with Debian's python3-torch (same LibTorch 1.13 and
OpenBLAS as rmarl). Prints the median ms per round of --reps blocks, and JSON.

usage: /usr/bin/python3 bench/pytorch_round.py [--threads 1] [--rounds 50] [--reps 5] [--scenario spread]
"""
import argparse
import json
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


def mlp(n_in, n_out, hidden=64):
    net = nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                        nn.Linear(hidden, n_out))
    for m in net:
        if isinstance(m, nn.Linear):
            nn.init.xavier_uniform_(m.weight)
            nn.init.zeros_(m.bias)
    return net


def gumbel_softmax(logits):
    u = torch.rand_like(logits).clamp(1e-20, 1 - 2**-24)
    return F.softmax(logits - torch.log(-torch.log(u)), dim=-1)


class Agent:
    def __init__(self, obs_dim, joint_dim):
        self.actor, self.target_actor = mlp(obs_dim, 5), mlp(obs_dim, 5)
        self.critic, self.target_critic = mlp(joint_dim, 1), mlp(joint_dim, 1)
        self.target_actor.load_state_dict(self.actor.state_dict())
        self.target_critic.load_state_dict(self.critic.state_dict())
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=0.01)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=0.01)


def clip_per_tensor(net, max_norm=0.5):
    for p in net.parameters():
        torch.nn.utils.clip_grad_norm_([p], max_norm)


def soft_update(online, target, tau=0.01):
    with torch.no_grad():
        for p, t in zip(online.parameters(), target.parameters()):
            t.mul_(1 - tau).add_(p, alpha=tau)


def update(agents, i, batch, gamma=0.95):
    obs, act, rew, next_obs = batch
    me = agents[i]
    with torch.no_grad():
        next_act = [gumbel_softmax(a.target_actor(o)) for a, o in zip(agents, next_obs)]
        y = rew[i] + gamma * me.target_critic(torch.cat(next_obs + next_act, 1)).squeeze(-1)
    q = me.critic(torch.cat(obs + act, 1)).squeeze(-1)
    critic_loss = (q - y).pow(2).mean()
    me.critic_opt.zero_grad()
    critic_loss.backward()
    clip_per_tensor(me.critic)
    me.critic_opt.step()
    logits = me.actor(obs[i])
    policy_act = list(act)
    policy_act[i] = gumbel_softmax(logits)
    actor_loss = -me.critic(torch.cat(obs + policy_act, 1)).mean() + 1e-3 * logits.pow(2).mean()
    me.actor_opt.zero_grad()
    actor_loss.backward()
    clip_per_tensor(me.actor)
    me.actor_opt.step()
    soft_update(me.actor, me.target_actor)
    soft_update(me.critic, me.target_critic)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=50)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--scenario", choices=["spread", "tag"], default="spread")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(1)
    dims = [18, 18, 18] if a.scenario == "spread" else [16, 16, 16, 14]
    joint = sum(d + 5 for d in dims)
    agents = [Agent(d, joint) for d in dims]
    n = 1024

    def batch():
        return ([torch.randn(n, d) for d in dims],
                [F.softmax(torch.randn(n, 5), -1) for _ in dims],
                [torch.randn(n) for _ in dims], [torch.randn(n, d) for d in dims])

    batches = [batch() for _ in dims]
    for _ in range(5):
        for i in range(len(dims)):
            update(agents, i, batches[i])
    blocks = []
    for _ in range(a.reps):
        t = time.perf_counter()
        for _ in range(a.rounds):
            for i in range(len(dims)):
                update(agents, i, batches[i])
        blocks.append(1e3 * (time.perf_counter() - t) / a.rounds)
    ms = statistics.median(blocks)
    print(f"pytorch-python simple_{a.scenario} threads {a.threads} maddpg update {ms:.2f} ms/round",
          flush=True)
    print(json.dumps({"benchmark": "pytorch_round", "scenario": "simple_" + a.scenario,
                      "threads": a.threads, "algorithm": "maddpg", "update_ms": round(ms, 3)}))


if __name__ == "__main__":
    main()
