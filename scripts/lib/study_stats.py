"""The statistics every study report shares: seed-unit Student-t intervals and the
probability of improvement (rliable's P(X > Y) over seed pairs) with a bootstrap interval.
Pure Python; deterministic (the bootstrap is seeded)."""
import math
import random

# Two-sided 95% Student-t critical values by degrees of freedom (standard tables).
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
       9: 2.262, 10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120,
       17: 2.110, 18: 2.101, 19: 2.093, 20: 2.086, 25: 2.060, 30: 2.042, 40: 2.021, 60: 2.000,
       120: 1.980}


def t95(df):
    """The critical value for df degrees of freedom (the next lower tabled df above 20)."""
    if df < 1:
        raise ValueError(f"t95: df must be >= 1, got {df}")
    if df in T95:
        return T95[df]
    below = max(k for k in T95 if k < df)
    return T95[below] if df < 1000 else 1.960


def mean_ci(xs):
    """(mean, half-width of the Student-t 95% interval over xs, n); half-width NaN for n < 2."""
    n = len(xs)
    if n == 0:
        return float("nan"), float("nan"), 0
    m = sum(xs) / n
    if n < 2:
        return m, float("nan"), n
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1))
    return m, t95(n - 1) * sd / math.sqrt(n), n


def prob_improvement(xs, ys):
    """P(X > Y) over every pair (x, y), ties counting one half."""
    if not xs or not ys:
        return float("nan")
    wins = sum((x > y) + 0.5 * (x == y) for x in xs for y in ys)
    return wins / (len(xs) * len(ys))


def prob_improvement_ci(xs, ys, resamples=10000, seed=1):
    """(P(X > Y), lower, upper): a percentile bootstrap 95% interval, resampling the seeds of
    each arm with replacement."""
    p = prob_improvement(xs, ys)
    rng = random.Random(seed)
    draws = sorted(prob_improvement([rng.choice(xs) for _ in xs], [rng.choice(ys) for _ in ys])
                   for _ in range(resamples))
    return p, draws[int(0.025 * resamples)], draws[min(resamples - 1, int(0.975 * resamples))]


def apart(a, b):
    """+1 when interval a = (mean, half) lies above b, -1 below, 0 when they overlap."""
    if any(math.isnan(v) for v in (*a, *b)):
        return 0
    if a[0] - a[1] > b[0] + b[1]:
        return 1
    if a[0] + a[1] < b[0] - b[1]:
        return -1
    return 0


def json_clean(x):
    """x with every NaN replaced by None (JSON has no NaN), through dicts, lists and tuples."""
    if isinstance(x, float) and math.isnan(x):
        return None
    if isinstance(x, dict):
        return {k: json_clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_clean(v) for v in x]
    return x


def write_report(dirname, lines, report):
    """DIR/README.md (the lines) and DIR/report.json (NaN as null, keys sorted)."""
    import json
    with open(f"{dirname}/README.md", "w") as fh:
        fh.write("\n".join(lines))
    with open(f"{dirname}/report.json", "w") as fh:
        json.dump(json_clean(report), fh, indent=1, sort_keys=True)
        fh.write("\n")
