#!/usr/bin/python3
"""Metrics probes for scripts/netfault-test.sh (Debian's python3, standard library only).

  netfault_probe.py sample URL OUT [--token FILE] [--ca FILE] [--interval 1]
      Scrapes URL every --interval seconds until SIGTERM and appends one JSON line per scrape
      to OUT: {"t": start, "te": end (unix times), "ok": true, "m": {series: value}}
      (histogram buckets left out),
      or {"t": ..., "ok": false, "error": "..."} when the scrape failed (a frozen or
      unreachable host). Each scrape is bounded by min(interval, 2) s.
  netfault_probe.py scrape URL [--token FILE] [--ca FILE]
      One scrape, every series as one JSON object on stdout (exit 1 if it failed).
  netfault_probe.py quantiles BEFORE AFTER NAME Q [Q ...]
      Quantiles (seconds) of the histogram NAME between two scrapes (files of `scrape`):
      the difference of the cumulative buckets, interpolated linearly inside a bucket as
      Prometheus's histogram_quantile does; prints "count q1 q2 ..." ("0" with no
      observation in between).
  netfault_probe.py window FILE T0 T1 KEY [KEY ...]
      Over the good samples of FILE with T0 <= t <= T1: for each KEY "first last min max" of
      its values, and the longest time without a good sample. One JSON object.
  netfault_probe.py monotone KEY FILE [FILE ...]
      Exit 1 (naming the file and time) if KEY ever decreases between two good samples of a
      file; prints the number of samples checked.

A series is named as Prometheus writes it, without the `actor` label an actor's own metrics
carry (rmarl_actor_policy_version, not rmarl_actor_policy_version{actor="..."}); other labels
stay (rmarl_replay_open_insert_streams, rmarl_learner_actor_alive{actor="123"}).
HTTPS URLs are checked against --ca (and the server's name in the URL); the token, if any,
goes as a bearer token.
"""
import json
import re
import signal
import ssl
import sys
import time
import urllib.request

_SERIES = re.compile(r'^([A-Za-z_:][A-Za-z0-9_:]*)(\{[^}]*\})?\s+(\S+)')


def parse(text, buckets=True):
    out = {}
    for line in text.splitlines():
        if not line or line.startswith('#'):
            continue
        m = _SERIES.match(line)
        if not m:
            continue
        name, labels, value = m.group(1), m.group(2) or '', m.group(3)
        if not buckets and name.endswith('_bucket'):
            continue
        labels = re.sub(r'(^\{|,)actor="[^"]*"', r'\1', labels).replace('{,', '{')
        if labels == '{}':
            labels = ''
        try:
            out[name + labels] = float(value)
        except ValueError:
            pass
    return out


def fetch(url, token=None, ca=None, timeout=2.0):
    headers = {}
    if token:
        with open(token) as f:
            headers['Authorization'] = 'Bearer ' + f.read().strip()
    context = None
    if url.startswith('https:'):
        context = ssl.create_default_context(cafile=ca)
    req = urllib.request.Request(url, headers=headers)
    with urllib.request.urlopen(req, timeout=timeout, context=context) as r:
        return r.read().decode()


def options(args):
    opts = {'token': None, 'ca': None, 'interval': 1.0}
    rest = []
    i = 0
    while i < len(args):
        a = args[i]
        if a.startswith('--') and a[2:] in opts:
            opts[a[2:]] = args[i + 1]
            i += 2
        else:
            rest.append(a)
            i += 1
    return rest, opts


def cmd_sample(args):
    (url, out), o = options(args)
    interval = float(o['interval'])
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    with open(out, 'a', buffering=1) as f:
        while not stop:
            t = time.time()
            try:
                m = parse(fetch(url, o['token'], o['ca'], min(interval, 2.0)), buckets=False)
                line = {'t': round(t, 3), 'te': round(time.time(), 3), 'ok': True, 'm': m}
            except Exception as e:  # A frozen, partitioned or restarting host.
                line = {'t': round(t, 3), 'ok': False, 'error': str(e)[:200]}
            f.write(json.dumps(line, separators=(',', ':')) + '\n')
            left = interval - (time.time() - t)
            if left > 0 and not stop:
                time.sleep(left)


def cmd_scrape(args):
    (url,), o = options(args)
    try:
        print(json.dumps(parse(fetch(url, o['token'], o['ca']))))
    except Exception as e:
        print(f'netfault_probe: {url}: {e}', file=sys.stderr)
        sys.exit(1)


def buckets_of(m, name):
    b = []
    for k, v in m.items():
        mm = re.fullmatch(re.escape(name) + r'_bucket\{le="([^"]+)"\}', k)
        if mm:
            b.append((float('inf') if mm.group(1) == '+Inf' else float(mm.group(1)), v))
    return sorted(b)


def cmd_quantiles(args):
    before, after, name = json.load(open(args[0])), json.load(open(args[1])), args[2]
    qs = [float(q) for q in args[3:]]
    b0 = dict(buckets_of(before, name))
    b1 = buckets_of(after, name)
    cum = [(le, c - b0.get(le, 0)) for le, c in b1]
    total = cum[-1][1] if cum else 0
    if total <= 0:
        print(0)
        return
    res = []
    for q in qs:
        rank, prev_le, prev_c = q * total, 0.0, 0.0
        for le, c in cum:
            if c >= rank:
                if le == float('inf'):  # As histogram_quantile: the highest finite bound.
                    res.append(prev_le)
                else:
                    res.append(prev_le + (le - prev_le) * ((rank - prev_c) / max(c - prev_c, 1e-12)))
                break
            prev_le, prev_c = le, c
    print(int(total), *[f'{x:.6f}' for x in res])


def good_samples(path):
    out = []
    for line in open(path):
        try:
            s = json.loads(line)
        except ValueError:
            continue  # A line cut short by the sampler's end.
        out.append(s)
    return out


def cmd_window(args):
    path, t0, t1, keys = args[0], float(args[1]), float(args[2]), args[3:]
    samples = [s for s in good_samples(path) if t0 <= s['t'] <= t1]
    good = [s for s in samples if s.get('ok')]
    res = {'samples': len(samples), 'good': len(good)}
    times = [t0] + [s['t'] for s in good] + [t1]
    res['max_gap_s'] = round(max(b - a for a, b in zip(times, times[1:])), 3)
    for k in keys:
        v = [s['m'][k] for s in good if k in s['m']]
        res[k] = [v[0], v[-1], min(v), max(v)] if v else None
    print(json.dumps(res))


def cmd_monotone(args):
    key, n = args[0], 0
    for path in args[1:]:
        last = None
        for s in good_samples(path):
            if not s.get('ok') or key not in s['m']:
                continue
            v = s['m'][key]
            n += 1
            if last is not None and v < last[1]:
                print(f'{path}: {key} went from {last[1]:g} (t={last[0]}) to {v:g} (t={s["t"]})')
                sys.exit(1)
            last = (s['t'], v)
    print(n)


def main():
    cmds = {'sample': cmd_sample, 'scrape': cmd_scrape, 'quantiles': cmd_quantiles,
            'window': cmd_window, 'monotone': cmd_monotone}
    if len(sys.argv) < 2 or sys.argv[1] not in cmds:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    cmds[sys.argv[1]](sys.argv[2:])


if __name__ == '__main__':
    main()
