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

  State(ServerOptions o, pipeline::Engine& e) : options(std::move(o)), engine(e), ioc(options.threads) {}
};

Server::Server(ServerOptions options, pipeline::Engine& engine)
    : state_(std::make_unique<State>(std::move(options), engine)) {
  ANCHORING_THROW_UNLESS(state_->options.threads >= 1, state_->options.threads);
}

Server::~Server() { Stop(); }

Status Server::Start() {
  std::lock_guard lock(state_->mutex);
  ANCHORING_THROW_UNLESS(state_->threads.empty(), "Server::Start called twice");
  boost::system::error_code ec;
  const auto address = net::ip::make_address(state_->options.bind_address, ec);
  if (ec)
    return InvalidArgumentError("--bind '" + state_->options.bind_address + "' is not an IP address")
        .WithDetail("field", "bind");
  state_->shared = std::make_shared<SharedState>();
  state_->shared->options = state_->options;
  state_->shared->id_seed = std::random_device{}();
  AddRoutes(state_->shared->router, state_->engine, state_->options);
  AddServiceRoutes(state_->shared->router, state_->engine, state_->shared->metrics);
  state_->shared->hub = std::make_shared<EventHub>(state_->ioc, state_->engine, state_->shared->metrics);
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

}  // namespace anchoring::server
