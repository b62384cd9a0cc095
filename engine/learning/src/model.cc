#include "anchoring/learning/model.h"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "anchoring/learning/crbm.h"
#include "anchoring/learning/hmm.h"
#include "anchoring/learning/lstm.h"

namespace anchoring::learning {

namespace {
constexpr const char* kFormat = "anchord-action-model";
constexpr int kVersion = 1;

nlohmann::json VectorJson(const Eigen::VectorXf& v) { return std::vector<float>(v.data(), v.data() + v.size()); }
}  // namespace

Result<std::unique_ptr<ActionModel>> MakeModel(const std::string& kind, const ModelSize& size) {
  if (size.components < 0 || size.hidden < 0 || size.order < 0)
    return InvalidArgumentError("model: sizes must be >= 1 (0 keeps the default)");
  auto refuse = [&](const char* what) {
    return InvalidArgumentError("model: " + kind + " has no " + what + " to set");
  };
  if (kind == "hmm") {
    if (size.hidden || size.order) return refuse(size.hidden ? "hidden units" : "order");
    HmmOptions o;
    if (size.components) o.candidate_components = {size.components};
    return std::unique_ptr<ActionModel>(std::make_unique<HmmModel>(o));
  }
  if (kind == "crbm") {
    if (size.components) return refuse("GMM components");
    CrbmOptions o;
    if (size.hidden) o.hidden_units = size.hidden;
    if (size.order) o.order = size.order;
    return std::unique_ptr<ActionModel>(std::make_unique<CrbmModel>(o));
  }
  if (kind == "lstm") {
    if (size.components || size.order) return refuse(size.order ? "order" : "GMM components");
    LstmOptions o;
    if (size.hidden) o.hidden = size.hidden;
    return std::unique_ptr<ActionModel>(std::make_unique<LstmModel>(o));
  }
  return InvalidArgumentError("model: unknown kind '" + kind + "' (expected hmm, crbm or lstm)");
}

Status SaveModel(const ActionModel& model, const std::vector<std::string>& classes, const Preprocessing& p,
                 const std::filesystem::path& path, const Participants& participants) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["kind"] = model.kind();
  j["classes"] = classes;
  j["preprocessing"] = {{"signals", SignalsName(p.signals)}, {"rate_hz", p.rate_hz},
                        {"velocity_limit", p.velocity_limit}, {"mean", VectorJson(p.mean)},
                        {"stddev", VectorJson(p.stddev)}};
  j["model"] = nlohmann::json::parse(model.Serialize());
  if (!participants.empty()) {
    nlohmann::json& out = j["participants"] = nlohmann::json::object();
    for (const auto& [action, pairs] : participants)
      for (const auto& [pair, share] : pairs) out[action].push_back({pair.first, pair.second, share});
  }
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) return UnavailableError("model: cannot write " + tmp.string());
    out << j.dump();
    if (!out.flush()) return UnavailableError("model: cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return UnavailableError("model: cannot rename " + tmp.string() + ": " + ec.message());
  return OkStatus();
}

double TookPartWith(const Participants& participants, const std::string& action, const std::string& a,
                    const std::string& b) {
  const auto it = participants.find(action);
  if (it == participants.end()) return 0.0;
  const auto pair = it->second.find(std::minmax(a, b));
  return pair == it->second.end() ? 0.0 : pair->second;
}

Eigen::VectorXf WithExperience(const Participants& participants, const std::vector<std::string>& classes,
                               const std::string& a, const std::string& b, const Eigen::VectorXf& probabilities) {
  if (participants.empty() || static_cast<std::size_t>(probabilities.size()) != classes.size()) return probabilities;
  Eigen::VectorXf weights(probabilities.size());
  double seen = 0;
  for (Eigen::Index k = 0; k < probabilities.size(); ++k) {
    const double share = TookPartWith(participants, classes[static_cast<std::size_t>(k)], a, b);
    seen += share;
    weights[k] = static_cast<float>(share + kExperienceFloor);
  }
  if (seen == 0) return probabilities;
  Eigen::VectorXf out = probabilities.cwiseProduct(weights);
  const float total = out.sum();
  return total > 0 ? Eigen::VectorXf(out / total) : probabilities;
}

Result<LoadedModel> LoadModel(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError("model: no file " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    return DataLossError("model: " + path.string() + " is not JSON: " + e.what());
  }
  auto fail = [&](const std::string& what) { return DataLossError("model: " + path.string() + ": " + what); };
  if (!j.is_object() || j.value("format", "") != kFormat) return fail("not an anchord action model (format)");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != kVersion)
    return fail("unsupported version (expected " + std::to_string(kVersion) + ")");
  LoadedModel out;
  try {
    out.classes = j.at("classes").get<std::vector<std::string>>();
    const nlohmann::json& pj = j.at("preprocessing");
    Result<Signals> signals = ParseSignals(pj.at("signals").get<std::string>());
    if (!signals.ok()) return fail("preprocessing.signals: " + signals.status().message());
    out.preprocessing.signals = *signals;
    out.preprocessing.rate_hz = pj.at("rate_hz").get<double>();
    out.preprocessing.velocity_limit = pj.at("velocity_limit").get<float>();
    const std::vector<float> mean = pj.at("mean").get<std::vector<float>>();
    const std::vector<float> stddev = pj.at("stddev").get<std::vector<float>>();
    if (mean.size() != stddev.size()) return fail("preprocessing: mean and stddev differ in size");
    out.preprocessing.mean = Eigen::Map<const Eigen::VectorXf>(mean.data(), static_cast<Eigen::Index>(mean.size()));
    out.preprocessing.stddev =
        Eigen::Map<const Eigen::VectorXf>(stddev.data(), static_cast<Eigen::Index>(stddev.size()));
    Result<std::unique_ptr<ActionModel>> model = MakeModel(j.at("kind").get<std::string>());
    if (!model.ok()) return fail(model.status().message());
    out.model = std::move(model).value();
    ANCHORING_RETURN_IF_ERROR(out.model->Deserialize(j.at("model").dump()));
    if (j.contains("participants")) {
      for (const auto& [action, pairs] : j.at("participants").get<std::map<std::string, nlohmann::json>>())
        for (const nlohmann::json& entry : pairs) {
          if (!entry.is_array() || entry.size() != 3) return fail("participants." + action + ": [a, b, share] entries");
          const std::string first = entry[0].get<std::string>(), second = entry[1].get<std::string>();
          const auto [a, b] = std::minmax(first, second);  // references to the two above
          const double share = entry[2].get<double>();
          if (!(share >= 0.0 && share <= 1.0))
            return fail("participants." + action + "." + a + "+" + b + ": a share in [0, 1], not " +
                        std::to_string(share));
          out.participants[action][{a, b}] = share;
        }
    }
  } catch (const nlohmann::json::exception& e) {
    return fail(e.what());
  }
  if (static_cast<int>(out.classes.size()) != out.model->classes())
    return fail("classes: " + std::to_string(out.classes.size()) + " names for a model of " +
                std::to_string(out.model->classes()));
  return out;
}

}  // namespace anchoring::learning
