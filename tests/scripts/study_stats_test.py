"""scripts/lib/study_stats.py against hand computations."""
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../scripts/lib"))
import study_stats as st  # noqa: E402

# mean 2, sample sd 1, n 3: half-width 4.303 / sqrt(3).
m, h, n = st.mean_ci([1, 2, 3])
assert (m, n) == (2, 3) and abs(h - 4.303 / math.sqrt(3)) < 1e-12, (m, h, n)
m, h, n = st.mean_ci([5])
assert m == 5 and math.isnan(h) and n == 1
assert st.t95(4) == 2.776 and st.t95(22) == 2.086 and st.t95(5000) == 1.960
try:
    st.t95(0)
    raise AssertionError("t95(0) must raise")
except ValueError:
    pass
# 3 x 3 pairs: (2 > 1), (2 = 2) half, (3 > 1), (3 > 2), (3 = 3) half, (1 = 1) half: 4.5 / 9.
assert st.prob_improvement([1, 2, 3], [1, 2, 3]) == 0.5
assert st.prob_improvement([4, 5], [1, 2]) == 1.0
assert st.prob_improvement([1], [2]) == 0.0
p, lo, hi = st.prob_improvement_ci([4, 5, 6], [1, 2, 3])
assert p == 1.0 and lo == 1.0 and hi == 1.0  # Every resample still wins every pair.
p, lo, hi = st.prob_improvement_ci([1, 3, 5], [2, 3, 4])
assert 0 <= lo <= p <= hi <= 1 and lo < hi
assert st.prob_improvement_ci([1, 3, 5], [2, 3, 4]) == (p, lo, hi)  # Seeded: the same.
assert st.apart((5, 1), (2, 1)) == 1 and st.apart((2, 1), (5, 1)) == -1
assert st.apart((3, 1), (4.5, 1)) == 0 and st.apart((3, float("nan")), (9, 1)) == 0
print("study_stats_test: ok")
