// anchord bench api: the service under load while the pipeline runs the
// simulated kitchen at full rate (--rate max), all in this process, on an
// ephemeral loopback port. Prints one JSON line (README.md, Performance).
//
//   http    --connections keep-alive connections (one client thread each)
//           send GET /api/v1/anchors back to back for --seconds; the same
//           load on GET /api/v1/health (a route that serialises next to
//           nothing) is the same-run baseline: requests/s, p50/p95/p99 ms.
//   stream  --clients WebSocket clients (one io thread reads them all) and
//           one stalled client (connects, never reads) for --seconds: the
//           anchor events each reader got against the ones the engine
//           published from that reader's first frame on (all, or not),
//           messages/s, whether the stalled client is still connected
//           (GET /metrics), and the pipeline's frame rate without clients
//           (the --seconds before they connect) and with them.
//   dashboard --dashboards clients subscribed as web/ is (every type plus
//           camera, the JPEG images) for --seconds: camera messages/s and
//           KB per client, and the frame rate with them against the same
//           frame rate without clients.
// The cached built-in classifier and action model (or --data MODEL) are used
// when `anchord models` has made them; otherwise perception runs without
// categories and there is no recognition (the JSON says which).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "anchoring/client/client.h"
#include "anchoring/core/log.h"
#include "anchoring/pipeline/classifier_training.h"
#include "anchoring/pipeline/engine.h"
#include "anchoring/pipeline/source_factory.h"
#include "anchoring/server/server.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
namespace websocket = beast::websocket;
using Steady = std::chrono::steady_clock;

double Round(double x, double scale) { return std::round(x * scale) / scale; }

double Quantile(std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const std::size_t i = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[std::min(i, sorted.size() - 1)];
}

// Frames the pipeline processed over `seconds`, per second.
double MeasureFrameRate(const pipeline::Engine& engine, double seconds) {
  const std::uint64_t before = engine.status().frames_received;
  const auto start = Steady::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const double elapsed = std::chrono::duration<double>(Steady::now() - start).count();
  return static_cast<double>(engine.status().frames_received - before) / elapsed;
}

struct LoadResult {
  std::uint64_t requests = 0, errors = 0;
  double rps = 0, p50_ms = 0, p95_ms = 0, p99_ms = 0, frame_rate = 0;
  std::size_t body_bytes = 0;
  nlohmann::ordered_json Json() const {
    return {{"requests", requests}, {"errors", errors},          {"rps", Round(rps, 1)},
            {"p50_ms", Round(p50_ms, 1000)}, {"p95_ms", Round(p95_ms, 1000)}, {"p99_ms", Round(p99_ms, 1000)},
            {"body_bytes", body_bytes}, {"frame_rate", Round(frame_rate, 10)}};
  }
};

// `connections` keep-alive clients, each on its own thread, GET `target`
// back to back for `seconds`.
LoadResult HammerRoute(std::uint16_t port, const std::string& target, int connections, double seconds,
                       const pipeline::Engine& engine) {
  std::vector<std::vector<double>> latencies(connections);
  std::vector<std::uint64_t> errors(connections, 0);
  std::vector<std::size_t> bytes(connections, 0);
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  const std::uint64_t frames_before = engine.status().frames_received;
  const auto start = Steady::now();
  for (int c = 0; c < connections; ++c) {
    threads.emplace_back([&, c] {
      net::io_context ioc;
      beast::tcp_stream stream(ioc);
      beast::error_code ec;
      stream.socket().connect({net::ip::make_address("127.0.0.1"), port}, ec);
      if (ec) {
        ++errors[c];
        return;
      }
      stream.socket().set_option(net::ip::tcp::no_delay(true));
      http::request<http::empty_body> request{http::verb::get, target, 11};
      request.set(http::field::host, "127.0.0.1");
      request.keep_alive(true);
      beast::flat_buffer buffer;
      latencies[c].reserve(200000);
      while (!stop.load(std::memory_order_relaxed)) {
        const auto t0 = Steady::now();
        http::write(stream, request, ec);
        http::response<http::string_body> response;
        if (!ec) http::read(stream, buffer, response, ec);
        if (ec || response.result_int() != 200) {
          ++errors[c];
          if (ec) return;
          continue;
        }
        latencies[c].push_back(std::chrono::duration<double, std::milli>(Steady::now() - t0).count());
        bytes[c] = response.body().size();
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  stop = true;
  for (std::thread& t : threads) t.join();
  const double elapsed = std::chrono::duration<double>(Steady::now() - start).count();
  LoadResult r;
  std::vector<double> all;
  for (int c = 0; c < connections; ++c) {
    all.insert(all.end(), latencies[c].begin(), latencies[c].end());
    r.errors += errors[c];
    r.body_bytes = std::max(r.body_bytes, bytes[c]);
  }
  std::sort(all.begin(), all.end());
  r.requests = all.size();
  r.rps = static_cast<double>(all.size()) / elapsed;
  r.p50_ms = Quantile(all, 0.50);
  r.p95_ms = Quantile(all, 0.95);
  r.p99_ms = Quantile(all, 0.99);
  r.frame_rate = static_cast<double>(engine.status().frames_received - frames_before) / elapsed;
  return r;
}

// One reading WebSocket client: counts anchor.* messages and all messages,
// and remembers the frame of its first anchor message.
class Reader : public std::enable_shared_from_this<Reader> {
 public:
  explicit Reader(net::io_context& ioc) : ws_(ioc) {}
  beast::error_code Connect(std::uint16_t port) {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).connect({net::ip::make_address("127.0.0.1"), port}, ec);
    if (!ec) ws_.handshake("127.0.0.1", "/api/v1/stream", ec);
    return ec;
  }
  /// Sends one client message (a subscribe) before reading starts.
  beast::error_code Send(const std::string& text) {
    beast::error_code ec;
    ws_.write(net::buffer(text), ec);
    return ec;
  }
  void Start() { DoRead(); }
  std::uint64_t camera_messages() const { return camera_messages_.load(); }
  std::uint64_t camera_bytes() const { return camera_bytes_.load(); }
  std::uint64_t anchor_messages() const { return anchor_messages_.load(); }
  std::uint64_t messages() const { return messages_.load(); }
  std::uint64_t first_frame() const { return first_frame_.load(); }
  std::uint64_t last_frame() const { return last_frame_.load(); }
  bool failed() const { return failed_.load(); }
  void Close() {
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

 private:
  void DoRead() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->OnRead(ec); });
  }
  void OnRead(beast::error_code ec) {
    if (ec) {
      failed_ = true;
      return;
    }
    // Messages start {"type":"...","frame":N (stream_codec.h); no JSON parse needed to count them.
    const auto data = buffer_.cdata();
    const std::string_view text(static_cast<const char*>(data.data()), data.size());
    ++messages_;
    if (text.rfind("{\"type\":\"camera\"", 0) == 0) {
      ++camera_messages_;
      camera_bytes_ += text.size();
    }
    if (text.rfind("{\"type\":\"anchor.", 0) == 0) {
      ++anchor_messages_;
      const std::size_t at = text.find("\"frame\":");
      if (at != std::string_view::npos) {
        const std::uint64_t frame = std::strtoull(text.data() + at + 8, nullptr, 10);
        if (first_frame_ == 0) first_frame_ = frame;
        last_frame_ = frame;
      }
    }
    buffer_.consume(buffer_.size());
    DoRead();
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::atomic<std::uint64_t> anchor_messages_{0}, messages_{0}, first_frame_{0}, last_frame_{0};
  std::atomic<std::uint64_t> camera_messages_{0}, camera_bytes_{0};
  std::atomic<bool> failed_{false};
};

double MetricValue(const std::string& page, const std::string& name) {
  std::istringstream in(page);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(name + " ", 0) == 0) return std::stod(line.substr(name.size() + 1));
  return -1;
}

}  // namespace

int RunApiBench(const po::variables_map& vm) {
  const double seconds = vm["seconds"].as<double>();
  const int connections = vm["connections"].as<int>();
  const int clients = vm["clients"].as<int>();
  const int dashboards = vm["dashboards"].as<int>();
  const int http_threads = vm["http-threads"].as<int>();
  if (!(seconds >= 1 && seconds <= 600)) return UsageError("bench", "--seconds must be in [1, 600]");
  if (connections < 1 || connections > 256) return UsageError("bench", "--connections must be in [1, 256]");
  if (clients < 1 || clients > 1000) return UsageError("bench", "--clients must be in [1, 1000]");
  if (dashboards < 1 || dashboards > 100) return UsageError("bench", "--dashboards must be in [1, 100]");
  if (http_threads < 1 || http_threads > 64) return UsageError("bench", "--http-threads must be in [1, 64]");
  SetLogLevel(LogLevel::kWarning);

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("anchord_bench_api_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  struct Cleanup {
    std::filesystem::path dir;
    ~Cleanup() { std::filesystem::remove_all(dir); }
  } cleanup{dir};

  Result<std::unique_ptr<sensor::FrameSource>> source = pipeline::MakeFrameSource("sim", {}, 1);
  if (!source.ok()) return UsageError("bench", source.status().message());
  SystemClock clock;
  pipeline::EngineOptions options;
  options.log_stats = false;
  options.playback.rate = *sensor::Rate::Parse("max");
  options.db_path = (dir / "anchord.db").string();
  const std::string data_dir = DefaultDataDir();
  const bool have_classifier = std::filesystem::is_regular_file(BuiltinClassifierPath(data_dir));
  const std::filesystem::path action_model =
      vm.count("data") ? std::filesystem::path(vm["data"].as<std::string>()) : BuiltinActionModelPath(data_dir);
  const bool have_actions = std::filesystem::is_regular_file(action_model);
  if (vm.count("data") && !have_actions) return UsageError("bench", "--data '" + action_model.string() + "' is not a file");
  if (have_classifier) {
    Result<std::shared_ptr<const perception::BuiltinClassifier>> classifier =
        pipeline::LoadOrTrainBuiltinClassifier(BuiltinClassifierPath(data_dir), options.perceiver.segmenter);
    if (!classifier.ok()) return UsageError("bench", classifier.status().message());
    options.classifier = *classifier;
  }
  if (have_actions) {
    Result<learning::LoadedModel> model = learning::LoadModel(action_model);
    if (!model.ok()) return UsageError("bench", model.status().message());
    options.action_model = std::make_shared<const learning::LoadedModel>(std::move(model).value());
  }
  Result<std::unique_ptr<pipeline::Engine>> opened = pipeline::Engine::Open(std::move(source).value(), options, clock);
  if (!opened.ok()) {
    std::cerr << "anchord bench: " << opened.status().message() << "\n";
    return kExitFailure;
  }
  pipeline::Engine& engine = **opened;
  server::ServerOptions server_options;
  server_options.port = 0;
  server_options.threads = http_threads;
  server::Server server(server_options, engine);
  if (Status s = server.Start(); !s.ok()) {
    std::cerr << "anchord bench: " << s.message() << "\n";
    return kExitFailure;
  }
  // Per frame, the anchor events the engine published (stream types only:
  // recognition's kAction events go out as action.predicted).
  std::mutex published_mutex;
  std::vector<std::uint64_t> published(1, 0);  // by frame number
  const std::uint64_t listener = engine.Subscribe([&](const pipeline::EngineEvent& e) {
    std::uint64_t n = 0;
    for (const anchors::AnchorEvent& a : e.events) n += a.kind != anchors::EventKind::kAction;
    std::lock_guard lock(published_mutex);
    if (published.size() <= e.frame) published.resize(e.frame + 1, 0);
    published[e.frame] = n;
  });
  engine.Start();
  std::this_thread::sleep_for(std::chrono::seconds(3));  // warm-up: anchors acquired, caches filled

  // HTTP: the baseline route first, then the anchors.
  const std::uint16_t port = server.port();
  const LoadResult health = HammerRoute(port, "/api/v1/health", connections, seconds, engine);
  const LoadResult anchors_load = HammerRoute(port, "/api/v1/anchors", connections, seconds, engine);

  // Stream: the frame rate without clients, then with dashboards, then with the readers.
  const double rate_without = MeasureFrameRate(engine, seconds);
  nlohmann::ordered_json dashboard;
  {
    net::io_context dash_ioc;
    std::vector<std::shared_ptr<Reader>> dash;
    for (int i = 0; i < dashboards; ++i) {
      auto r = std::make_shared<Reader>(dash_ioc);
      if (r->Connect(port) || r->Send(R"({"type":"subscribe","types":["anchor.acquired","anchor.reacquired",)"
                                      R"("anchor.tracked","anchor.lost","anchor.deleted","anchor.merged",)"
                                      R"("anchor.relabelled","action.predicted","stats","camera"]})"))
        continue;
      r->Start();
      dash.push_back(std::move(r));
    }
    std::thread dash_io([&dash_ioc] { dash_ioc.run(); });
    const auto start = Steady::now();
    const double rate_dash = MeasureFrameRate(engine, seconds);
    const double elapsed = std::chrono::duration<double>(Steady::now() - start).count();
    std::uint64_t cameras = 0, bytes = 0;
    for (const auto& r : dash) {
      cameras += r->camera_messages();
      bytes += r->camera_bytes();
      r->Close();
    }
    dash_ioc.stop();
    dash_io.join();
    const double per_client = dash.empty() ? 0 : static_cast<double>(cameras) / dash.size() / elapsed;
    dashboard = {{"clients", dash.size()},
                 {"camera_messages_per_s_per_client", Round(per_client, 10)},
                 {"camera_kb_per_message", Round(cameras ? bytes / 1024.0 / cameras : 0, 10)},
                 {"frame_rate_without", Round(rate_without, 10)},
                 {"frame_rate_with", Round(rate_dash, 10)},
                 {"frame_rate_ratio", Round(rate_without > 0 ? rate_dash / rate_without : 0, 1000)}};
  }
  net::io_context ioc;
  std::vector<std::shared_ptr<Reader>> readers;
  int connect_failures = 0;
  for (int i = 0; i < clients; ++i) {
    auto r = std::make_shared<Reader>(ioc);
    if (r->Connect(port)) {
      ++connect_failures;
      continue;
    }
    r->Start();
    readers.push_back(std::move(r));
  }
  // The stalled client: the handshake, then nothing is ever read.
  net::io_context stalled_ioc;
  websocket::stream<net::ip::tcp::socket> stalled(stalled_ioc);
  beast::error_code stalled_ec;
  stalled.next_layer().connect({net::ip::make_address("127.0.0.1"), port}, stalled_ec);
  if (!stalled_ec) stalled.handshake("127.0.0.1", "/api/v1/stream", stalled_ec);
  std::thread io([&ioc] { ioc.run(); });
  const auto stream_start = Steady::now();
  const double rate_with = MeasureFrameRate(engine, seconds);
  std::string page;
  if (Result<client::Response> r = client::Client("127.0.0.1", port).Get("/metrics"); r.ok()) page = r->body;
  // Stop the pipeline (its last frame counted too), let the readers drain, then compare.
  engine.Stop();
  engine.Unsubscribe(listener);
  const double stream_seconds = std::chrono::duration<double>(Steady::now() - stream_start).count();
  std::uint64_t last_frame;
  {
    std::lock_guard lock(published_mutex);
    last_frame = published.size() - 1;
  }
  std::uint64_t expected_total = 0, received_total = 0, messages_total = 0;
  int complete = 0, failed = 0;
  for (int wait = 0; wait < 500; ++wait) {  // up to 5 s for the last messages
    bool all = true;
    for (const auto& r : readers) all &= r->failed() || r->last_frame() >= last_frame;
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  double worst = 1.0;
  for (const auto& r : readers) {
    std::uint64_t expected = 0;
    for (std::uint64_t f = r->first_frame(); f != 0 && f <= last_frame; ++f) expected += published[f];
    expected_total += expected;
    received_total += r->anchor_messages();
    messages_total += r->messages();
    complete += r->anchor_messages() == expected && expected > 0;
    failed += r->failed();
    if (expected > 0) worst = std::min(worst, static_cast<double>(r->anchor_messages()) / expected);
  }
  std::uint64_t published_total = 0;
  for (std::uint64_t n : published) published_total += n;
  const double stalled_connected = MetricValue(page, "anchord_stream_clients");
  for (const auto& r : readers) r->Close();
  server.Stop();
  ioc.stop();
  io.join();

  const nlohmann::ordered_json stream = {
      {"clients", readers.size()},
      {"connect_failures", connect_failures},
      {"stalled_client", !stalled_ec},
      {"seconds", Round(stream_seconds, 100)},
      {"anchor_events_published", published_total},
      {"anchor_events_expected", expected_total},
      {"anchor_events_received", received_total},
      {"clients_with_every_event", complete},
      {"worst_received_ratio", Round(worst, 10000)},
      {"clients_failed", failed},
      {"messages_per_s", Round(static_cast<double>(messages_total) / stream_seconds, 1)},
      {"messages_per_s_per_client", Round(static_cast<double>(messages_total) / stream_seconds / std::max<std::size_t>(1, readers.size()), 1)},
      {"connected_at_end", stalled_connected},
      {"stalled_still_connected", stalled_connected == static_cast<double>(readers.size()) + 1},
      {"dropped", MetricValue(page, "anchord_stream_clients_dropped_total")},
      {"thinned", MetricValue(page, "anchord_stream_messages_thinned_total")},
      {"frame_rate_without", Round(rate_without, 10)},
      {"frame_rate_with", Round(rate_with, 10)},
      {"frame_rate_ratio", Round(rate_without > 0 ? rate_with / rate_without : 0, 1000)}};
  std::cout << nlohmann::ordered_json{{"bench", "api"},
                                      {"seconds", seconds},
                                      {"connections", connections},
                                      {"http_threads", http_threads},
                                      {"classifier", have_classifier ? "builtin" : "none"},
                                      {"actions", have_actions ? action_model.filename().string() : "none"},
                                      {"anchors", anchors_load.Json()},
                                      {"health", health.Json()},
                                      {"rps_ratio", Round(health.rps > 0 ? anchors_load.rps / health.rps : 0, 1000)},
                                      {"stream", stream},
                                      {"dashboard", dashboard}}
                   .dump()
            << "\n";
  return kExitOk;
}

}  // namespace anchoring::cli
