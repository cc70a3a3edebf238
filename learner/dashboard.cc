#include "learner/dashboard.h"

namespace rmarl::learner {

const char* const kDashboardHtml = R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>rmarl learner</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
 body { font: 14px system-ui, sans-serif; margin: 1em 2em; color: #222; }
 h1 { font-size: 1.3em; margin: 0 0 .2em; } #summary { color: #555; margin-bottom: 1em; }
 .grid { display: grid; grid-template-columns: repeat(auto-fit, minmax(420px, 1fr)); gap: 1em; }
 .card { border: 1px solid #ddd; border-radius: 6px; padding: .6em; }
 .card h2 { font-size: 1em; margin: 0 0 .4em; } canvas { width: 100% !important; height: 220px !important; }
 table { border-collapse: collapse; width: 100%; } td, th { border-bottom: 1px solid #eee; padding: 2px 6px; text-align: right; }
 th:first-child, td:first-child { text-align: left; } .dead { color: #b00; } #error { color: #b00; }
</style></head><body>
<h1>rmarl learner <span id="run"></span></h1>
<div id="summary">loading…</div><div id="error"></div>
<div class="grid">
 <div class="card"><h2>Team returns (true and noisy)</h2><canvas id="returns"></canvas></div>
 <div class="card"><h2>Scenario metrics (agents)</h2><canvas id="metrics"></canvas></div>
 <div class="card"><h2>Throughput</h2><canvas id="rates"></canvas></div>
 <div class="card"><h2>Replay size and rate limiter</h2><canvas id="replay"></canvas></div>
 <div class="card"><h2>Losses (mean over the recent updates)</h2><canvas id="losses"></canvas></div>
 <div class="card"><h2>Actors</h2><table id="actors"><thead><tr><th>actor</th><th>alive</th><th>version</th><th>lag</th><th>env steps</th><th>episodes</th><th>last seen</th></tr></thead><tbody></tbody></table></div>
</div>
<script src="/static/chart.js"></script>
<script>
"use strict";
const colors = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf", "#7f7f7f"];
const charts = {};
const hist = []; let next = 0;  // The history points so far, and the newest one's number.
function chart(id, yTitle, y2Title) {
  const scales = { x: { type: "linear", title: { display: true, text: "env steps" } },
                   y: { title: { display: true, text: yTitle } } };
  if (y2Title) scales.y2 = { position: "right", title: { display: true, text: y2Title }, grid: { drawOnChartArea: false } };
  charts[id] = new Chart(document.getElementById(id), { type: "line", data: { datasets: [] },
    options: { animation: false, parsing: false, normalized: true, spanGaps: true,
               elements: { point: { radius: 0 } }, scales: scales } });
  return charts[id];
}
function setSeries(c, series) {  // series: [{label, points:[{x,y}], axis}]
  series.forEach((s, i) => {
    let d = c.data.datasets.find(d => d.label === s.label);
    if (!d) { d = { label: s.label, data: [], borderColor: colors[c.data.datasets.length % colors.length],
                    borderWidth: 1.5, yAxisID: s.axis || "y" }; c.data.datasets.push(d); }
    d.data = s.points;
  });
  c.update();
}
// A "#token=..." fragment (never sent to the server) is kept for the tab and taken out of the
// address bar at once: how a link or a headless browser hands the page its token.
if (location.hash.startsWith("#token=")) {
  sessionStorage.setItem("rmarl_token", decodeURIComponent(location.hash.slice(7)).trim());
  history.replaceState(null, "", location.pathname + location.search);
}
function token() { return sessionStorage.getItem("rmarl_token") || ""; }
async function refresh() {
  const headers = token() ? { Authorization: "Bearer " + token() } : {};
  let r;
  try { r = await fetch("/api/status?after=" + next, { headers: headers, cache: "no-store" }); }
  catch (e) { document.getElementById("error").textContent = "the learner did not answer: " + e; return; }
  if (r.status === 401 || r.status === 403) {
    const t = prompt("The learner requires a token: the read-only monitor token " +
                     "(credentials/monitor.token) suffices:");
    if (t) sessionStorage.setItem("rmarl_token", t.trim());
    return;
  }
  if (!r.ok) { document.getElementById("error").textContent = "HTTP " + r.status; return; }
  document.getElementById("error").textContent = "";
  const j = await r.json(), s = j.status;
  // Only the points after `next` come each time; a restarted learner numbers from 1 again.
  if (j.history_next < next) { hist.length = 0; next = 0; return refresh(); }
  for (const p of j.history) if (p.n > next) hist.push(p);
  if (hist.length > 1800) hist.splice(0, hist.length - 1800);
  next = j.history_next;
  const h = hist;
  window.rmarlLast = j;
  document.getElementById("run").textContent = s.run_id + " (" + s.config.env.scenario + ")";
  document.getElementById("summary").textContent =
    s.env_steps + " / " + s.max_env_steps + " env steps · " + s.updates + " updates · version " +
    s.weights_version + " · " + s.live_actors + " of " + s.actors.length + " actors live · " +
    (s.healthy ? "healthy" : "UNHEALTHY: " + s.health_reason) + (s.finished ? " · finished" : "");
  const pts = key => h.filter(p => p[key] !== undefined && p[key] !== null).map(p => ({ x: p.env_steps, y: p[key] }));
  const teams = [];
  for (const t of ["agents", "adversaries"])
    for (const k of ["true", "noisy"]) if (h.some(p => p[t + "_" + k] !== undefined)) teams.push({ label: t + " " + k, points: pts(t + "_" + k) });
  setSeries(charts.returns, teams);
  const mkeys = new Set(); h.forEach(p => Object.keys(p).forEach(k => { if (k.startsWith("metric:")) mkeys.add(k); }));
  setSeries(charts.metrics, [...mkeys].map(k => ({ label: k.slice(7), points: pts(k) })));
  const lkeys = new Set(); h.forEach(p => Object.keys(p).forEach(k => { if (k.startsWith("loss:")) lkeys.add(k); }));
  setSeries(charts.losses, [...lkeys].sort().map(k => ({ label: k.slice(5), points: pts(k) })));
  setSeries(charts.rates, [{ label: "updates/s", points: pts("updates_per_s") },
                           { label: "env steps/s", points: pts("env_steps_per_s"), axis: "y2" }]);
  setSeries(charts.replay, [{ label: "replay size", points: pts("replay_size") },
                            { label: "limiter diff", points: pts("limiter_diff"), axis: "y2" }]);
  // For tests and scripts: the number of points each chart now holds, from the chart objects.
  const counts = {};
  for (const [id, c] of Object.entries(charts)) counts[id] = c.data.datasets.reduce((n, d) => n + d.data.length, 0);
  document.body.dataset.points = JSON.stringify(counts);
  document.body.dataset.refreshes = String(Number(document.body.dataset.refreshes || 0) + 1);
  document.body.dataset.history = JSON.stringify({ points: h.length, distinct: new Set(h.map(p => p.n)).size });
  const body = document.querySelector("#actors tbody"); body.innerHTML = "";
  for (const a of s.actors) {
    const tr = document.createElement("tr"); if (!a.alive) tr.className = "dead";
    const seen = a.last_seen_unix_ms > 0 ? ((Date.now() - a.last_seen_unix_ms) / 1000).toFixed(1) + " s ago" : "never";
    for (const v of [a.actor_id, a.alive ? "yes" : "no", a.policy_version, a.policy_lag, a.env_steps, a.episodes, seen]) {
      const td = document.createElement("td"); td.textContent = v; tr.appendChild(td); }
    body.appendChild(tr);
  }
}
if (typeof Chart === "undefined") {
  document.getElementById("error").textContent = "Chart.js did not load (install libjs-chart.js)";
} else {
  chart("returns", "return"); chart("metrics", "value"); chart("rates", "updates/s", "env steps/s");
  chart("replay", "transitions", "inserts x spi - samples"); chart("losses", "loss");
  refresh(); setInterval(refresh, 2000);
}
</script></body></html>
)HTML";

}  // namespace rmarl::learner
