// An example planner: asks anchord "which anchor is being stirred?" until it
// names one (or the time runs out), then fetches that anchor and prints one
// JSON line a task planner could act on: the anchor, its category and
// position, the anchor it is stirred with, and the evidence.
//
//   anchord-planner [--host 127.0.0.1] [--port 8080] [--question "..."] [--timeout-s 60]
//
// The token for a daemon that has one comes from ANCHORD_TOKEN (asking is a
// POST, a write). Exit 0 with the answer, 1 when nothing was named in time,
// 2 for bad flags, 3 when the daemon cannot be reached or refuses.
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "anchoring/client/client.h"

namespace {

int Usage(const std::string& why) {
  std::cerr << "anchord-planner: " << why
            << "\nusage: anchord-planner [--host H] [--port P] [--question Q] [--timeout-s S]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string host = "127.0.0.1", question = "which anchor is being stirred?";
  int port = 8080;
  double timeout_s = 60;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return Usage(flag + " needs a value");
    const std::string value = argv[++i];
    try {
      if (flag == "--host") host = value;
      else if (flag == "--port") port = std::stoi(value);
      else if (flag == "--question") question = value;
      else if (flag == "--timeout-s") timeout_s = std::stod(value);
      else return Usage("unknown flag " + flag);
    } catch (const std::exception&) {
      return Usage(flag + " '" + value + "' is not a number");
    }
  }
  if (port < 1 || port > 65535) return Usage("--port must be 1-65535");
  const char* token = std::getenv("ANCHORD_TOKEN");
  anchoring::client::Client client(host, static_cast<std::uint16_t>(port), token ? token : "");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::string last_reason;
  while (true) {
    auto asked = client.Post("/api/v1/ask", {{"question", question}});
    if (!asked.ok()) {
      std::cerr << "anchord-planner: " << asked.status().message() << "\n";
      return 3;
    }
    const nlohmann::json answer = asked->json();
    if (asked->status != 200) {
      std::cerr << "anchord-planner: " << asked->status << " " << asked->body << "\n";
      return 3;
    }
    if (answer.contains("anchors") && answer["anchors"].is_array() && !answer["anchors"].empty()) {
      const nlohmann::json& best = answer["anchors"][0];
      const std::string id = best.value("anchor_id", "");
      auto anchor = client.Get("/api/v1/anchors/" + id);
      nlohmann::json out = {{"question", question},
                            {"anchor_id", id},
                            {"category", best.value("category", "")},
                            {"score", best.value("score", 0.0)},
                            {"with", best.value("with", "")},
                            {"action", answer.value("action", "")},
                            {"evidence", best.value("evidence", nlohmann::json::object())}};
      if (anchor.ok() && anchor->status == 200) out["position"] = anchor->json().value("position", nlohmann::json());
      std::cout << out.dump() << "\n";
      return 0;
    }
    if (answer.contains("reason") && answer["reason"].is_string()) last_reason = answer["reason"];
    if (std::chrono::steady_clock::now() >= deadline) {
      std::cerr << "anchord-planner: nothing named within " << timeout_s << " s"
                << (last_reason.empty() ? "" : " (" + last_reason + ")") << "\n";
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
}
