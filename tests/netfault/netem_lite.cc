// netem-lite: delay, jitter, loss and reordering for packets that iptables hands to an NFQUEUE
// queue, for scripts/netfault-test.sh on kernels built without sch_netem (this project's CI
// machines have CONFIG_NET_SCH_NETEM unset but NFQUEUE built in). Every packet of the queue is
// held for delay +- jitter (uniform) and then accepted; with probability `reorder` it is held
// `reorder_extra` longer, so packets behind it overtake it; with probability `loss` it is
// dropped at once. Only the packet's id crosses to user space (NFQNL_COPY_META).
//
//   netem-lite --queue N [--delay_ms 25] [--jitter_ms 5] [--loss 0] [--reorder 0]
//              [--reorder_extra_ms 20] [--seed 1]
//
// Runs until SIGTERM/SIGINT, then accepts every held packet and prints its counts as one JSON
// line on stdout. Run it in the namespace whose iptables rule queues the packets. The rule
// should carry --queue-bypass, so packets pass unharmed when no netem-lite is bound.
// glibc's networking headers first: they tell the kernel's not to define in_addr again.
#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <linux/netfilter.h>
#include <linux/netfilter/nfnetlink.h>
#include <linux/netfilter/nfnetlink_queue.h>
#include <linux/netlink.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <queue>
#include <random>
#include <string>
#include <vector>

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

using Clock = std::chrono::steady_clock;

struct Held {
  Clock::time_point release;
  uint64_t order;  // Ties keep arrival order.
  uint32_t id;
  bool operator>(const Held& o) const {
    return release != o.release ? release > o.release : order > o.order;
  }
};

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "netem-lite: %s: %s\n", what.c_str(), std::strerror(errno));
  std::exit(1);
}

// One nfnetlink message to the queue subsystem: header, nfgenmsg, then attributes.
class Message {
 public:
  Message(uint16_t type, uint16_t queue, uint16_t flags) {
    buf_.resize(NLMSG_HDRLEN + NLMSG_ALIGN(sizeof(nfgenmsg)));
    auto* h = reinterpret_cast<nlmsghdr*>(buf_.data());
    h->nlmsg_type = static_cast<uint16_t>((NFNL_SUBSYS_QUEUE << 8) | type);
    h->nlmsg_flags = static_cast<uint16_t>(NLM_F_REQUEST | flags);
    auto* g = reinterpret_cast<nfgenmsg*>(buf_.data() + NLMSG_HDRLEN);
    g->nfgen_family = AF_UNSPEC;
    g->version = NFNETLINK_V0;
    g->res_id = htons(queue);
  }
  void Put(uint16_t type, const void* data, size_t len) {
    const size_t at = buf_.size();
    buf_.resize(at + NLA_ALIGN(NLA_HDRLEN + len));
    auto* a = reinterpret_cast<nlattr*>(buf_.data() + at);
    a->nla_type = type;
    a->nla_len = static_cast<uint16_t>(NLA_HDRLEN + len);
    std::memcpy(buf_.data() + at + NLA_HDRLEN, data, len);
  }
  void Send(int fd) {
    reinterpret_cast<nlmsghdr*>(buf_.data())->nlmsg_len = static_cast<uint32_t>(buf_.size());
    sockaddr_nl to{};
    to.nl_family = AF_NETLINK;
    if (sendto(fd, buf_.data(), buf_.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)) < 0)
      Die("sendto");
  }

 private:
  std::vector<char> buf_;
};

void Verdict(int fd, uint16_t queue, uint32_t id, uint32_t verdict) {
  Message m(NFQNL_MSG_VERDICT, queue, 0);
  nfqnl_msg_verdict_hdr v{htonl(verdict), htonl(id)};
  m.Put(NFQA_VERDICT_HDR, &v, sizeof(v));
  m.Send(fd);
}

double Flag(int argc, char** argv, const char* name, double def) {
  const std::string prefix = std::string("--") + name;
  for (int i = 1; i < argc; ++i) {
    if (prefix == argv[i] && i + 1 < argc) return std::atof(argv[i + 1]);
    if (std::string(argv[i]).rfind(prefix + "=", 0) == 0) return std::atof(argv[i] + prefix.size() + 1);
  }
  return def;
}

}  // namespace

int main(int argc, char** argv) {
  const int queue = static_cast<int>(Flag(argc, argv, "queue", -1));
  if (queue < 0 || queue > 65535) {
    std::fprintf(stderr, "usage: netem-lite --queue N [--delay_ms D] [--jitter_ms J] [--loss P] "
                         "[--reorder P] [--reorder_extra_ms E] [--seed S]\n");
    return 2;
  }
  const double delay_ms = Flag(argc, argv, "delay_ms", 25), jitter_ms = Flag(argc, argv, "jitter_ms", 5);
  const double loss = Flag(argc, argv, "loss", 0), reorder = Flag(argc, argv, "reorder", 0);
  const double extra_ms = Flag(argc, argv, "reorder_extra_ms", 20);
  std::mt19937_64 rng(static_cast<uint64_t>(Flag(argc, argv, "seed", 1)));
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  const int fd = socket(AF_NETLINK, SOCK_RAW, NETLINK_NETFILTER);
  if (fd < 0) Die("socket(NETLINK_NETFILTER)");
  sockaddr_nl local{};
  local.nl_family = AF_NETLINK;
  if (bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof(local)) < 0) Die("bind");
  int rcvbuf = 8 << 20;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof(rcvbuf));
  const uint16_t q = static_cast<uint16_t>(queue);
  {
    Message bind_cmd(NFQNL_MSG_CONFIG, q, NLM_F_ACK);
    nfqnl_msg_config_cmd cmd{NFQNL_CFG_CMD_BIND, 0, htons(AF_INET)};
    bind_cmd.Put(NFQA_CFG_CMD, &cmd, sizeof(cmd));
    bind_cmd.Send(fd);
    Message params(NFQNL_MSG_CONFIG, q, NLM_F_ACK);
    nfqnl_msg_config_params p{htonl(0), NFQNL_COPY_META};
    params.Put(NFQA_CFG_PARAMS, &p, sizeof(p));
    const uint32_t maxlen = htonl(65536);
    params.Put(NFQA_CFG_QUEUE_MAXLEN, &maxlen, sizeof(maxlen));
    const uint32_t flags = htonl(NFQA_CFG_F_FAIL_OPEN), mask = htonl(NFQA_CFG_F_FAIL_OPEN);
    params.Put(NFQA_CFG_MASK, &mask, sizeof(mask));
    params.Put(NFQA_CFG_FLAGS, &flags, sizeof(flags));
    params.Send(fd);
  }
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGINT, OnSignal);

  std::priority_queue<Held, std::vector<Held>, std::greater<Held>> held;
  uint64_t seen = 0, dropped = 0, reordered = 0, order = 0;
  std::vector<char> buf(1 << 16);
  while (!g_stop) {
    int timeout = 100;
    if (!held.empty()) {
      const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(
          held.top().release - Clock::now());
      timeout = static_cast<int>(std::max<int64_t>(0, std::min<int64_t>(100, wait.count())));
    }
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, timeout) > 0) {
      ssize_t n = recv(fd, buf.data(), buf.size(), MSG_DONTWAIT);
      if (n < 0 && errno != EAGAIN && errno != EINTR && errno != ENOBUFS) Die("recv");
      for (auto* h = reinterpret_cast<nlmsghdr*>(buf.data()); n > 0 && NLMSG_OK(h, n);
           h = NLMSG_NEXT(h, n)) {
        if (h->nlmsg_type == NLMSG_ERROR) {
          const auto* e = reinterpret_cast<const nlmsgerr*>(NLMSG_DATA(h));
          if (e->error != 0) {
            errno = -e->error;
            Die("the kernel refused the queue configuration");
          }
          continue;
        }
        if ((h->nlmsg_type & 0xff) != NFQNL_MSG_PACKET) continue;
        const int attrs = static_cast<int>(h->nlmsg_len) - NLMSG_HDRLEN - NLMSG_ALIGN(sizeof(nfgenmsg));
        auto* a = reinterpret_cast<nlattr*>(reinterpret_cast<char*>(NLMSG_DATA(h)) +
                                            NLMSG_ALIGN(sizeof(nfgenmsg)));
        for (int left = attrs; left >= static_cast<int>(NLA_HDRLEN) && a->nla_len >= NLA_HDRLEN &&
                               a->nla_len <= left;
             left -= NLA_ALIGN(a->nla_len),
                 a = reinterpret_cast<nlattr*>(reinterpret_cast<char*>(a) + NLA_ALIGN(a->nla_len))) {
          if ((a->nla_type & NLA_TYPE_MASK) != NFQA_PACKET_HDR) continue;
          nfqnl_msg_packet_hdr ph;
          std::memcpy(&ph, reinterpret_cast<char*>(a) + NLA_HDRLEN, sizeof(ph));
          const uint32_t id = ntohl(ph.packet_id);
          ++seen;
          if (unit(rng) < loss) {
            ++dropped;
            Verdict(fd, q, id, NF_DROP);
            break;
          }
          double ms = delay_ms + jitter_ms * (2 * unit(rng) - 1);
          if (unit(rng) < reorder) {
            ms += extra_ms;
            ++reordered;
          }
          held.push({Clock::now() + std::chrono::microseconds(static_cast<int64_t>(
                                        std::max(0.0, ms) * 1000)),
                     order++, id});
          break;
        }
      }
    }
    for (const auto now = Clock::now(); !held.empty() && held.top().release <= now; held.pop()) {
      Verdict(fd, q, held.top().id, NF_ACCEPT);
    }
  }
  for (; !held.empty(); held.pop()) Verdict(fd, q, held.top().id, NF_ACCEPT);
  std::printf("{\"queue\":%d,\"packets\":%llu,\"dropped\":%llu,\"reordered\":%llu}\n", queue,
              static_cast<unsigned long long>(seen), static_cast<unsigned long long>(dropped),
              static_cast<unsigned long long>(reordered));
  close(fd);
  return 0;
}
