#include "anchoring/server/server.h"

#include <boost/asio/io_context.hpp>
#include <random>
#include <thread>
#include <vector>

#include "anchoring/core/log.h"
#include "event_hub.h"
#include "handlers/handlers.h"
#include "listener.h"

namespace anchoring::server {

namespace net = boost::asio;

struct Server::State {
  ServerOptions options;
  pipeline::Engine& engine;  // queries are const; commands (writes) are not
  net::io_context ioc;
  std::shared_ptr<SharedState> shared;
  std::shared_ptr<Listener> listener;
  std::vector<std::thread> threads;
  std::mutex mutex;  // guards Start/Stop

  std::function<void(Router&)> extra_routes;

  State(ServerOptions o, pipeline::Engine& e) : options(std::move(o)), engine(e), ioc(options.threads) {}
};

namespace {

// Loopback: 127.0.0.0/8, ::1, and 127.x mapped into IPv6.
bool IsLoopback(const net::ip::address& address) {
  if (address.is_v4()) return address.to_v4().is_loopback();
  const net::ip::address_v6 v6 = address.to_v6();
  if (v6.is_v4_mapped()) return net::ip::make_address_v4(net::ip::v4_mapped, v6).is_loopback();
  return v6.is_loopback();
}

}  // namespace

Status CheckServerOptions(const ServerOptions& o) {
  boost::system::error_code ec;
  const auto address = net::ip::make_address(o.bind_address, ec);
  if (ec) return InvalidArgumentError("--bind '" + o.bind_address + "' is not an IP address").WithDetail("field", "bind");
  ANCHORING_RETURN_IF_ERROR(CheckTokenSyntax(o.token));
  if (o.token.empty() && !IsLoopback(address))
    return FailedPreconditionError("refusing to listen on " + o.bind_address +
                                   " without a token: anyone on the network could change the daemon's state. "
                                   "Give --token (or ANCHORD_TOKEN), or bind a loopback address such as 127.0.0.1")
        .WithDetail("field", "token");
  if (!(o.rate_limit >= 0 && o.rate_limit <= 1e9))
    return InvalidArgumentError("--rate-limit must be in [0, 1e9] requests/s (0 turns it off)")
        .WithDetail("field", "rate-limit");
  if (!(o.rate_burst >= 1 && o.rate_burst <= 1e9))
    return InvalidArgumentError("--rate-burst must be in [1, 1e9] requests").WithDetail("field", "rate-burst");
  return OkStatus();
}

Server::Server(ServerOptions options, pipeline::Engine& engine, std::function<void(Router&)> extra_routes)
    : state_(std::make_unique<State>(std::move(options), engine)) {
  state_->extra_routes = std::move(extra_routes);
  ANCHORING_THROW_UNLESS(state_->options.threads >= 1, state_->options.threads);
}

Server::~Server() { Stop(); }

Status Server::Start() {
  std::lock_guard lock(state_->mutex);
  ANCHORING_THROW_UNLESS(state_->threads.empty(), "Server::Start called twice");
  ANCHORING_RETURN_IF_ERROR(CheckServerOptions(state_->options));
  const ServerOptions& o = state_->options;
  const auto address = net::ip::make_address(o.bind_address);
  state_->shared = std::make_shared<SharedState>();
  state_->shared->options = o;
  state_->shared->id_seed = std::random_device{}();
  if (o.rate_limit > 0) state_->shared->rate_limiter = std::make_unique<RateLimiter>(o.rate_limit, o.rate_burst);
  Router& router = state_->shared->router;
  // The write rules, for every route there is and will be (security.h).
  router.AddCheck([token = o.token](const ApiRequest& r) -> Status {
    if (!IsWriteMethod(r.method)) return OkStatus();
    auto header = [&r](const char* name) {
      const auto it = r.headers.find(name);
      return it == r.headers.end() ? std::string_view() : std::string_view(it->second);
    };
    ANCHORING_RETURN_IF_ERROR(CheckBearer(header("authorization"), token));
    return CheckJsonBody(header("content-type"), r.body);
  });
  AddRoutes(router, state_->engine, o);
  if (state_->extra_routes) state_->extra_routes(router);
  AddServiceRoutes(router, state_->engine, state_->shared->metrics, state_->shared->camera_jpeg, o.web_root);
  state_->shared->hub = std::make_shared<EventHub>(state_->ioc, state_->engine, state_->shared->metrics,
                                                   state_->shared->camera_jpeg);
  state_->listener = std::make_shared<Listener>(state_->ioc, state_->shared);
  ANCHORING_RETURN_IF_ERROR(state_->listener->Bind({address, state_->options.port}));
  state_->listener->Run();
  state_->shared->hub->Start();
  for (int i = 0; i < state_->options.threads; ++i) state_->threads.emplace_back([this] { state_->ioc.run(); });
  LOG_INFO << "serving http://" << state_->options.bind_address << ":" << port() << "/";
  return OkStatus();
}

void Server::Stop() {
  std::lock_guard lock(state_->mutex);
  if (state_->threads.empty()) return;
  state_->listener->Close();
  // Stream clients get a 1001 close; wait a little for them to take it
  // (a stalled one cannot, and is cut when the io_context stops).
  state_->shared->hub->Stop();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (state_->shared->hub->clients() > 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  state_->ioc.stop();
  for (std::thread& t : state_->threads) t.join();
  state_->threads.clear();
}

std::uint16_t Server::port() const { return state_->listener ? state_->listener->port() : 0; }

std::vector<std::pair<std::string, std::string>> Server::routes() const {
  std::lock_guard lock(state_->mutex);
  return state_->shared ? state_->shared->router.routes() : std::vector<std::pair<std::string, std::string>>{};
}

}  // namespace anchoring::server
