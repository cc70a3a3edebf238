#!/usr/bin/env bash
# The evaluation half of scripts/reproduce-paper.sh (it calls this): cross-play of the trained
# runs in OUT/runs with `rmarlctl eval`, then the paper-layout tables (Markdown and CSV), the
# plots (PNG through gnuplot) and provenance.md in OUT.
#   scripts/paper-tables.sh --out DIR --scenarios "..." --algorithms "..." --lambdas "..."
#       --seeds "..." --eval_episodes N --episodes N
# Evaluations already in OUT/eval are reused (resumable).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="" SCENARIOS="" ALGORITHMS="" LAMBDAS="" SEEDS="" EVAL_EPISODES=1000 EPISODES=""
while (($#)); do
  case "$1" in
    --out) OUT=$2 ;; --scenarios) SCENARIOS=$2 ;; --algorithms) ALGORITHMS=$2 ;;
    --lambdas) LAMBDAS=$2 ;; --seeds) SEEDS=$2 ;; --eval_episodes) EVAL_EPISODES=$2 ;;
    --episodes) EPISODES=$2 ;;
    *) echo "paper-tables: unknown argument '$1'" >&2; exit 2 ;;
  esac
  shift 2
done
[[ -d "$OUT/runs" ]] || { echo "paper-tables: --out $OUT has no runs/ (train first)" >&2; exit 2; }
BUILD=${BUILD_DIR:-build}
START=$SECONDS

has_adversaries() { [[ "$1" != "simple_spread" ]]; }
source scripts/lib/runs.sh
eval_one() { eval_json "$1" "$2" "$3" "$4" "$EVAL_EPISODES" paper-tables; }  # out agents adv lambda

echo "paper-tables: cross-play evaluation ($EVAL_EPISODES episodes each)"
for sc in $SCENARIOS; do for l in $LAMBDAS; do
  for a in $ALGORITHMS; do
    if has_adversaries "$sc"; then
      for b in $ALGORITHMS; do for i in $SEEDS; do for j in $SEEDS; do
        eval_one "$OUT/eval/$sc/lambda$l/${a}_vs_${b}/s${i}_s${j}.json" \
          "$OUT/runs/$sc/${a}_lambda${l}_seed$i" "$OUT/runs/$sc/${b}_lambda${l}_seed$j" "$l"
      done; done; done
    else
      for i in $SEEDS; do
        eval_one "$OUT/eval/$sc/lambda$l/${a}/s$i.json" "$OUT/runs/$sc/${a}_lambda${l}_seed$i" \
          "$OUT/runs/$sc/${a}_lambda${l}_seed$i" "$l"
      done
    fi
  done
done; done

python3 - "$OUT" "$SCENARIOS" "$ALGORITHMS" "$LAMBDAS" "$SEEDS" <<'PY'
import csv, glob, json, math, os, sys
out, scenarios, algos, lambdas, seeds = sys.argv[1], *[a.split() for a in sys.argv[2:6]]
def stats(xs):
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else 0.0
    return m, 1.96 * sd / math.sqrt(len(xs))
summary = []
for sc in scenarios:
    rows = []
    for l in lambdas:
        for a in algos:
            pairs = [(a, b) for b in algos] if sc != "simple_spread" else [(a, None)]
            for a_, b in pairs:
                d = f"{out}/eval/{sc}/lambda{l}/" + (f"{a_}_vs_{b}" if b else a_)
                files = sorted(glob.glob(d + "/*.json"))
                if not files:
                    continue
                evals = [json.load(open(f)) for f in files]
                row = {"scenario": sc, "lambda": l, "agents": a_, "adversaries": b or "-",
                       "evaluations": len(evals), "episodes_each": evals[0]["episodes"]}
                for name in evals[0]["metrics"]:
                    m, ci = stats([e["metrics"][name]["mean"] for e in evals])
                    row[name] = m
                    row[name + "_ci95"] = ci
                rows.append(row)
    if not rows:
        continue
    keys = list(rows[0].keys())
    with open(f"{out}/table_{sc}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    metrics = [k for k in keys if k not in ("scenario", "lambda", "agents", "adversaries",
                                            "evaluations", "episodes_each") and not k.endswith("_ci95")]
    with open(f"{out}/table_{sc}.md", "w") as f:
        f.write(f"### {sc} (cross-play: mean over {rows[0]['evaluations']} evaluations of "
                f"{rows[0]['episodes_each']} episodes, ± 95% CI over evaluations)\n\n")
        f.write("| λ | agents | adversaries | " + " | ".join(metrics) + " |\n")
        f.write("|" + "---|" * (3 + len(metrics)) + "\n")
        for r in rows:
            f.write(f"| {r['lambda']} | {r['agents']} | {r['adversaries']} | " +
                    " | ".join(f"{r[m]:.3f} ± {r[m + '_ci95']:.3f}" for m in metrics) + " |\n")
    summary.append(f"{out}/table_{sc}.md")

# Learning curves: per scenario, lambda and algorithm, mean and 95% band over seeds of the
# agents' true return per logging window (metrics.csv of each run).
for sc in scenarios:
    for l in lambdas:
        for a in algos:
            runs = [f"{out}/runs/{sc}/{a}_lambda{l}_seed{s}/metrics.csv" for s in seeds]
            tables = [list(csv.DictReader(open(r))) for r in runs if os.path.exists(r)]
            if not tables:
                continue
            n = min(len(t) for t in tables)
            with open(f"{out}/curve_{sc}_{a}_lambda{l}.dat", "w") as f:
                f.write("# episodes agents_true mean lo hi success_mean success_lo success_hi "
                        "covered_any_step_mean covered_lo covered_hi\n")
                for k in range(n):
                    ep = int(tables[0][k]["episodes"])
                    m, ci = stats([float(t[k]["agents_true_return"]) for t in tables])
                    line = f"{ep} {m:.4f} {m - ci:.4f} {m + ci:.4f}"
                    # Success at the last step (ours), then cover at any step (the lineage's).
                    for name in ("success", "covered_any_step"):
                        if name in tables[0][k]:
                            sm, sci = stats([float(t[k][name]) for t in tables])
                            line += f" {sm:.4f} {sm - sci:.4f} {sm + sci:.4f}"
                    f.write(line + "\n")
print("\n".join(summary))
PY

# Plots (gnuplot; scripts/setup.sh installs gnuplot-nox).
if command -v gnuplot >/dev/null; then
  for sc in $SCENARIOS; do
    for l in $LAMBDAS; do
      plot="" sep="" c=0
      for a in $ALGORITHMS; do
        f="$OUT/curve_${sc}_${a}_lambda${l}.dat"
        c=$((c + 1))
        [[ -s $f ]] || continue
        plot+="$sep'$f' using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc $c title '$a 95%', '$f' using 1:2 with lines lw 2 lc $c title '$a'"
        sep=", "
      done
      [[ -n $plot ]] && gnuplot -e "set terminal pngcairo size 900,540 noenhanced; set output '$OUT/fig1_${sc}_lambda${l}.png'; set title '$sc, lambda $l: agents true return (sum over agents, 25 steps)'; set xlabel 'episodes'; set ylabel 'return'; set key bottom right; plot $plot" 2>/dev/null \
        || gnuplot -e "set terminal png size 900,540; set output '$OUT/fig1_${sc}_lambda${l}.png'; set title '$sc lambda $l'; plot $plot"
      if [[ $sc == simple_spread ]]; then
        plot="" sep="" c=0
        for a in $ALGORITHMS; do
          f="$OUT/curve_${sc}_${a}_lambda${l}.dat"
          c=$((c + 1))
          [[ -s $f ]] || continue
          plot+="$sep'$f' using 1:6:7 with filledcurves fs transparent solid 0.2 noborder lc $c title '$a 95%', '$f' using 1:5 with lines lw 2 lc $c title '$a'"
          sep=", "
        done
        [[ -n $plot ]] && gnuplot -e "set terminal pngcairo size 900,540 noenhanced; set output '$OUT/fig2_success_lambda${l}.png'; set title 'cooperative navigation, lambda $l: success rate (all landmarks occupied at the last step)'; set xlabel 'episodes'; set yrange [0:*]; plot $plot" 2>/dev/null || true
        plot="" sep="" c=0
        for a in $ALGORITHMS; do
          f="$OUT/curve_${sc}_${a}_lambda${l}.dat"
          c=$((c + 1))
          [[ -s $f ]] && (($(awk '!/^#/ { print NF; exit }' "$f") >= 10)) || continue
          plot+="$sep'$f' using 1:9:10 with filledcurves fs transparent solid 0.2 noborder lc $c title '$a 95%', '$f' using 1:8 with lines lw 2 lc $c title '$a'"
          sep=", "
        done
        [[ -n $plot ]] && gnuplot -e "set terminal pngcairo size 900,540 noenhanced; set output '$OUT/fig2_cover_lambda${l}.png'; set title 'cooperative navigation, lambda $l: every landmark overlapped by an agent at some step (the R-MADDPG lineage success)'; set xlabel 'episodes'; set yrange [0:*]; plot $plot" 2>/dev/null || true
      fi
    done
  done
  if [[ -s "$OUT/table_simple_spread.csv" ]]; then
    python3 - "$OUT" <<'PY'
import csv, sys
out = sys.argv[1]
rows = list(csv.DictReader(open(f"{out}/table_simple_spread.csv")))
with open(f"{out}/fig3_spread.dat", "w") as f:
    f.write("# label min_dist_sum ci occupied_landmarks ci\n")
    for r in rows:
        f.write(f"\"{r['agents']}-l{r['lambda']}\" {r['min_dist_sum']} {r['min_dist_sum_ci95']} "
                f"{r['occupied_landmarks']} {r['occupied_landmarks_ci95']}\n")
PY
    gnuplot -e "set terminal pngcairo size 1000,450 noenhanced; set output '$OUT/fig3_spread.png'; set multiplot layout 1,2; set style data histograms; set style histogram errorbars gap 2 lw 1; set style fill solid 0.6; set yrange [0:*]; set title 'min landmark distance sum (last step)'; plot '$OUT/fig3_spread.dat' using 2:3:xtic(1) notitle; set title 'occupied landmarks per step'; plot '$OUT/fig3_spread.dat' using 4:5:xtic(1) notitle; unset multiplot" 2>/dev/null || true
  fi
else
  echo "paper-tables: gnuplot not found (scripts/setup.sh installs gnuplot-nox): no PNG plots" >&2
fi

# Provenance.
{
  echo "# Provenance"
  echo
  echo "- git commit: $(git rev-parse HEAD 2>/dev/null || echo unknown)$(git diff --quiet 2>/dev/null || echo ' (with local changes)')"
  echo "- written: $(date -u +%Y-%m-%dT%H:%M:%SZ); evaluation wall time: $((SECONDS - START)) s"
  echo "- machine: $(nproc) cores, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n1), $(awk '/MemTotal/ {printf "%.0f GiB", $2/1048576}' /proc/meminfo)"
  echo "- grid: scenarios [$SCENARIOS], algorithms [$ALGORITHMS], lambdas [$LAMBDAS], seeds [$SEEDS], ${EPISODES:-?} episodes per run, $EVAL_EPISODES evaluation episodes, deterministic actions"
  echo "- each run's full config (preset, nature_form, m3ddpg_reference_quirks, seeds): runs/<scenario>/<run>/config.textproto; training wall seconds: runs/<scenario>/<run>/DONE"
  echo
  echo "| run | preset | nature_form | quirks | train s |"
  echo "|---|---|---|---|---|"
  for d in "$OUT"/runs/*/*/; do
    c="$d/config.textproto"
    [[ -f $c ]] || continue
    preset=$(sed -n 's/^ *preset: "\(.*\)"/\1/p' "$c" | head -n1)
    nature=$(sed -n 's/^ *nature_form: \(.*\)/\1/p' "$c" | head -n1)
    quirks=$(sed -n 's/^ *m3ddpg_reference_quirks: \(.*\)/\1/p' "$c" | head -n1)
    echo "| $(basename "$(dirname "$d")")/$(basename "$d") | ${preset:-openai-tf} | ${nature:-MODEL_BOX} | ${quirks:-false} | $(cat "$d/DONE" 2>/dev/null || echo -) |"
  done
} > "$OUT/provenance.md"
echo "paper-tables: wrote $OUT (tables, plots, provenance.md)"
