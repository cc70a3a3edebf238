// The learner's browser dashboard: one HTML page (with its script) that draws live charts
// from /api/status every 2 s with Chart.js, which the learner serves from Debian's
// libjs-chart.js (kChartJsPath) as /static/chart.js. Works offline; nothing is fetched from
// elsewhere. With tokens on, the page asks for the admin token once and keeps it in the
// tab's sessionStorage, sending it as a bearer token; it never goes into a URL.
#ifndef RMARL_LEARNER_DASHBOARD_H_
#define RMARL_LEARNER_DASHBOARD_H_

namespace rmarl::learner {

inline constexpr const char* kChartJsPath = "/usr/share/javascript/chart.js/chart.min.js";

extern const char* const kDashboardHtml;

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_DASHBOARD_H_
