// anchord bench conceptnet --data FILE|DIR: how long an affordance answer
// takes (paper §4.4, issue 7) with the ConceptNet upstream
//   offline  --conceptnet-offline: the offline base only
//   down     a refused port (127.0.0.1:1): each fetch fails at once
//   slow     a black hole the bench opens itself (accepts, never answers):
//            each fetch hangs until the client's 5 s timeout
// for the two callers: the HTTP proxy (waits up to ConceptNet::kProxyWait,
// 50 ms, for upstream) and the pipeline thread (waits 0). --data is the
// offline base's source (the flattened CSV of ../shared/data/conceptnet or
// ConceptNet's assertions dump), imported into a temporary database.
// --frames answers per case and caller, cycling over 10 kitchen concepts and
// 5 actions. Prints one JSON line: median, p95 and max in ms per case.
//
// Not measured here: the pipeline's frame rate on the simulated kitchen
// with recognition feeding CategoryAffords (it needs an action model, which
// takes minutes to train); README's Performance section measures it with
// anchord serve, offline against a black-hole upstream. The pipeline's own
// call is the "pipeline" latency here.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "anchoring/affordance/conceptnet.h"
#include "commands.h"

namespace anchoring::cli {

namespace {

using SteadyClock = std::chrono::steady_clock;

// Listens on 127.0.0.1:0, accepts, reads nothing, never answers.
class BlackHole {
 public:
  BlackHole() {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    ::listen(fd_, 64);
    socklen_t len = sizeof(addr);
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 20) <= 0) continue;
        const int c = ::accept(fd_, nullptr, nullptr);
        if (c >= 0) held_.push_back(c);
      }
    });
  }
  ~BlackHole() {
    stop_.store(true);
    thread_.join();
    for (int c : held_) ::close(c);
    ::close(fd_);
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  std::vector<int> held_;
  std::thread thread_;
};

nlohmann::json Summary(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  auto at = [&](double q) { return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * (ms.size() - 1) + 0.5))]; };
  auto round = [](double v) { return std::round(v * 1000) / 1000; };
  return {{"median_ms", round(at(0.5))}, {"p95_ms", round(at(0.95))}, {"max_ms", round(ms.back())}, {"n", ms.size()}};
}

}  // namespace

int RunConceptNetBench(const po::variables_map& vm) {
  if (!vm.count("data"))
    return UsageError("bench", "conceptnet needs --data FILE|DIR (the offline base to import, e.g. "
                               "../shared/data/conceptnet/kitchen_robot_kg_requests_output)");
  const int answers = vm["frames"].as<int>();
  if (answers < 1) return UsageError("bench", "--frames must be positive");
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("anchord_bench_conceptnet_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string db = (dir / "anchord.db").string();
  {
    Result<std::unique_ptr<affordance::KnowledgeBase>> kb = affordance::KnowledgeBase::Open(db);
    if (!kb.ok()) return UsageError("bench", kb.status().message());
    if (Result<affordance::ImportStats> s = (*kb)->Import(vm["data"].as<std::string>()); !s.ok()) {
      std::cerr << "anchord bench conceptnet: " << s.status().message() << "\n";
      return kExitFailure;
    }
  }
  const std::vector<std::string> concepts = {"spoon", "knife", "fork", "teacup", "glass",
                                             "butter_knife", "apple", "milk", "coffee", "refrigerator"};
  const std::vector<std::string> actions = {"stir", "slice", "pour", "cut", "drink"};
  BlackHole hole;
  nlohmann::json out = {{"bench", "conceptnet"}, {"answers_per_case", answers}};
  for (const auto& [name, url] : std::vector<std::pair<std::string, std::string>>{
           {"offline", ""}, {"down", "http://127.0.0.1:1"}, {"slow", hole.url()}}) {
    for (const auto& [caller, wait] : std::vector<std::pair<std::string, std::chrono::milliseconds>>{
             {"proxy", affordance::ConceptNet::kProxyWait}, {"pipeline", std::chrono::milliseconds(0)}}) {
      affordance::ConceptNetOptions o;
      o.db_path = db;
      o.offline = url.empty();
      o.client.base_url = url.empty() ? affordance::kConceptNetPublicApi : url;
      Result<std::unique_ptr<affordance::ConceptNet>> service = affordance::ConceptNet::Open(o);
      if (!service.ok()) {
        std::cerr << "anchord bench conceptnet: " << service.status().message() << "\n";
        return kExitFailure;
      }
      std::vector<double> ms;
      std::map<std::string, std::uint64_t> sources;
      for (int i = 0; i < answers; ++i) {
        const std::string& c = concepts[static_cast<std::size_t>(i) % concepts.size()];
        const std::string& a = actions[(static_cast<std::size_t>(i) / concepts.size()) % actions.size()];
        const auto t0 = SteadyClock::now();
        Result<affordance::Sourced<affordance::Affordance>> r = (*service)->Affords(c, a, wait);
        ms.push_back(std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count());
        ++sources[r.ok() ? affordance::SourceName(r->source) : "error"];
      }
      const auto t0 = SteadyClock::now();
      (*service)->Stop();
      nlohmann::json entry = Summary(ms);
      entry["sources"] = sources;
      entry["stop_ms"] = std::round(std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count() * 1000) / 1000;
      out[name][caller] = entry;
    }
  }
  std::filesystem::remove_all(dir);
  std::cout << out.dump() << "\n";
  return kExitOk;
}

}  // namespace anchoring::cli
