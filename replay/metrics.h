// The replay server's Prometheus metrics, rendered from the ReplayInfo that Info answers and
// the service's histograms.
#ifndef RMARL_REPLAY_METRICS_H_
#define RMARL_REPLAY_METRICS_H_

#include <string>

#include "replay/service.h"
#include "rmarl/v1/replay.pb.h"

namespace rmarl::replay {

std::string ReplayMetricsText(const v1::ReplayInfo& info, const ReplayServiceImpl& service);

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_METRICS_H_
