#include "anchoring/testing/fake_conceptnet.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>

namespace anchoring::testing {

namespace {

std::string Decode(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else if (s[i] == '+') {
      out += ' ';
    } else {
      out += s[i];
    }
  }
  return out;
}

std::map<std::string, std::string> QueryOf(const std::string& query) {
  std::map<std::string, std::string> out;
  std::size_t i = 0;
  while (i < query.size()) {
    std::size_t amp = query.find('&', i);
    if (amp == std::string::npos) amp = query.size();
    const std::string pair = query.substr(i, amp - i);
    const std::size_t eq = pair.find('=');
    if (eq != std::string::npos) out[Decode(pair.substr(0, eq))] = Decode(pair.substr(eq + 1));
    i = amp + 1;
  }
  return out;
}

nlohmann::json Node(const std::string& uri, const std::string& label) {
  const std::string term = affordance::ConceptUri(uri);
  return {{"@id", uri}, {"label", label}, {"language", uri.size() > 5 ? uri.substr(3, 2) : ""}, {"term", term}};
}

nlohmann::json EdgesBody(const std::string& id, const std::vector<affordance::Edge>& edges) {
  nlohmann::json list = nlohmann::json::array();
  for (const affordance::Edge& e : edges)
    list.push_back({{"@id", e.uri},
                    {"@type", "Edge"},
                    {"rel", {{"@id", e.rel}, {"@type", "Relation"}, {"label", e.rel.substr(e.rel.rfind('/') + 1)}}},
                    {"start", Node(e.start, e.start_label)},
                    {"end", Node(e.end, e.end_label)},
                    {"weight", e.weight},
                    {"surfaceText", e.surface_text.empty() ? nlohmann::json() : nlohmann::json(e.surface_text)},
                    {"dataset", e.dataset},
                    {"license", e.license.empty() ? "cc:by/4.0" : e.license},
                    {"sources", nlohmann::json::array()}});
  return {{"@context", {"http://api.conceptnet.io/ld/conceptnet5.7/context.ld.json"}},
          {"@id", id},
          {"edges", std::move(list)},
          {"view", {{"@id", id}, {"paginatedProperty", "edges"}}}};
}

void WriteAll(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;
    sent += static_cast<std::size_t>(n);
  }
}

}  // namespace

FakeConceptNet::FakeConceptNet(const affordance::KnowledgeBase& base) : base_(base) {}
FakeConceptNet::~FakeConceptNet() { Stop(); }

std::string FakeConceptNet::url() const { return "http://127.0.0.1:" + std::to_string(port_); }

std::vector<std::string> FakeConceptNet::targets() const {
  std::lock_guard lock(mutex_);
  return targets_;
}

Status FakeConceptNet::Start() {
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
  if (listen_fd_ < 0) return UnavailableError("fake conceptnet: no socket");
  const int one = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 || ::listen(listen_fd_, 64) != 0)
    return UnavailableError("fake conceptnet: cannot listen on 127.0.0.1");
  socklen_t len = sizeof(addr);
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
  acceptor_ = std::thread([this] { Accept(); });
  return OkStatus();
}

void FakeConceptNet::Stop() {
  if (stopping_.exchange(true)) return;
  wake_.notify_all();
  if (acceptor_.joinable()) acceptor_.join();
  {
    std::lock_guard lock(mutex_);
    for (int fd : open_fds_) ::shutdown(fd, SHUT_RDWR);
  }
  wake_.notify_all();
  std::vector<std::thread> threads;
  {
    std::lock_guard lock(mutex_);
    threads.swap(connections_);
  }
  for (std::thread& t : threads) t.join();
  if (listen_fd_ >= 0) ::close(listen_fd_);
  listen_fd_ = -1;
}

void FakeConceptNet::Accept() {
  while (!stopping_.load()) {
    pollfd p{listen_fd_, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;  // 20 ms: how soon Stop() is seen
    const int fd = ::accept(listen_fd_, nullptr, nullptr);
    if (fd < 0) continue;
    std::lock_guard lock(mutex_);
    open_fds_.push_back(fd);
    connections_.emplace_back([this, fd] { Serve(fd); });
  }
}

void FakeConceptNet::Serve(int fd) {
  // One request per connection (Connection: close), as libcurl's easy
  // handles here are one request each.
  std::string request;
  char buffer[4096];
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < 65536) {
    pollfd p{fd, POLLIN, 0};
    if (stopping_.load()) break;
    if (::poll(&p, 1, 20) <= 0) continue;
    const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
    if (n <= 0) break;
    request.append(buffer, static_cast<std::size_t>(n));
  }
  const std::size_t sp1 = request.find(' '), sp2 = request.find(' ', sp1 + 1);
  if (sp1 != std::string::npos && sp2 != std::string::npos) {
    const std::string target = request.substr(sp1 + 1, sp2 - sp1 - 1);
    {
      std::lock_guard lock(mutex_);
      targets_.push_back(target);
    }
    ++requests_;
    std::unique_lock lock(mutex_);
    const Mode mode = mode_.load();
    if (mode == Mode::kBlackHole) {
      wake_.wait(lock, [&] { return stopping_.load(); });
    } else if (delay_ms_.load() > 0) {
      wake_.wait_for(lock, std::chrono::milliseconds(delay_ms_.load()), [&] { return stopping_.load(); });
    }
    lock.unlock();
    if (!stopping_.load()) {
      int status = 200;
      std::string body, extra;
      if (fail_next_.load() > 0) {
        --fail_next_;
        status = 500;
        body = R"({"error": "fake failure"})";
      } else if (mode == Mode::kFailing) {
        status = 500;
        body = R"({"error": "fake failure"})";
      } else if (mode == Mode::kRateLimiting) {
        status = 429;
        body = R"({"error": "rate limited"})";
        extra = "Retry-After: " + std::to_string(retry_after_.load()) + "\r\n";
      } else {
        body = Answer(target, &status);
      }
      const char* reason = status == 200 ? "OK" : status == 404 ? "Not Found" : status == 429 ? "Too Many Requests"
                                                                                           : "Internal Server Error";
      WriteAll(fd, "HTTP/1.1 " + std::to_string(status) + " " + reason +
                       "\r\nContent-Type: application/ld+json\r\nConnection: close\r\n" + extra +
                       "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
    }
  }
  {
    std::lock_guard lock(mutex_);
    open_fds_.erase(std::remove(open_fds_.begin(), open_fds_.end(), fd), open_fds_.end());
  }
  ::close(fd);
}

std::string FakeConceptNet::Answer(const std::string& target, int* status) const {
  const std::size_t q = target.find('?');
  const std::string path = Decode(target.substr(0, q));
  const auto query = QueryOf(q == std::string::npos ? "" : target.substr(q + 1));
  const auto get = [&](const char* k) -> std::optional<std::string> {
    const auto it = query.find(k);
    if (it == query.end()) return std::nullopt;
    return it->second;
  };
  const std::size_t limit = get("limit") ? std::stoul(*get("limit")) : 20;
  if (path.rfind("/c/", 0) == 0) {
    affordance::EdgeQuery eq;
    eq.node = path;
    eq.limit = std::min<std::size_t>(limit, 1000);
    auto edges = base_.Query(eq);
    if (!edges.ok()) {
      *status = 500;
      return "{}";
    }
    return EdgesBody(path, *edges).dump();
  }
  if (path == "/query") {
    affordance::EdgeQuery eq;
    eq.start = get("start");
    eq.end = get("end");
    eq.rel = get("rel");
    eq.node = get("node");
    eq.other = get("other");
    eq.limit = std::min<std::size_t>(limit, 1000);
    auto edges = base_.Query(eq);
    if (!edges.ok()) {
      *status = 400;
      return R"({"error": "bad query"})";
    }
    return EdgesBody(target, *edges).dump();
  }
  if (path == "/relatedness" && get("node1") && get("node2")) {
    auto value = base_.Relatedness(*get("node1"), *get("node2"));
    if (!value.ok()) {
      *status = 400;
      return R"({"error": "bad relatedness"})";
    }
    return nlohmann::json{{"@id", target}, {"value", *value}}.dump();
  }
  if (path == "/uri" && get("language") && get("text")) {
    // The text held, not iterated through the temporary optional (which a
    // range-for over *get(...) would let die first).
    const std::string text = *get("text");
    std::string term;
    for (char c : text) term += c == ' ' ? '_' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return nlohmann::json{{"@id", "/c/" + *get("language") + "/" + term}}.dump();
  }
  *status = 404;
  return R"({"error": {"status": 404, "details": "no such path"}})";
}

void WriteSmallConceptNetCsv(const std::filesystem::path& file) {
  std::ofstream out(file);
  out << "subject,subject_id,relation,object,object_id,surface_text,weight\n"
         "a spoon,/c/en/spoon,UsedFor,stir soup,/c/en/stir_soup,[[a spoon]] is used for [[stir soup]],2.0\n"
         "a spoon,/c/en/spoon,UsedFor,stirring tea,/c/en/stirring_tea,[[a spoon]] is for [[stirring tea]],1.0\n"
         "spoon,/c/en/spoon,AtLocation,bowl,/c/en/bowl,You are likely to find [[a spoon]] in [[a bowl]],1.0\n"
         "spoon,/c/en/spoon,IsA,utensil,/c/en/utensil,,1.0\n"
         "wooden spoon,/c/en/wooden_spoon,IsA,spoon,/c/en/spoon,[[a wooden spoon]] is a kind of [[spoon]],1.0\n"
         "wooden spoon,/c/en/wooden_spoon,RelatedTo,wood,/c/en/wood,,1.0\n"
         "a knife,/c/en/knife,UsedFor,slicing,/c/en/slicing,[[a knife]] is for [[slicing]],3.0\n"
         "knife,/c/en/knife,CapableOf,cut,/c/en/cut,[[a knife]] can [[cut]],2.0\n"
         "knife,/c/en/knife,RelatedTo,fork,/c/en/fork,,1.0\n"
         "fork,/c/en/fork,RelatedTo,spoon,/c/en/spoon,,1.0\n"
         "fork,/c/en/fork,UsedFor,eating,/c/en/eating,[[a fork]] is for [[eating]],1.0\n"
         "cup,/c/en/cup,UsedFor,drinking,/c/en/drinking,[[a cup]] is for [[drinking]],2.0\n"
         "utensil,/c/en/utensil,RelatedTo,kitchen,/c/en/kitchen,,1.0\n";
}

}  // namespace anchoring::testing
