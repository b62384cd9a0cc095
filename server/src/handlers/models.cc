// POST /api/v1/models/train, GET /api/v1/models, GET /api/v1/jobs and
// /api/v1/jobs/{job_id}: training action models in the background
// (pipeline/training_jobs.h) on the labelled episodes (POST /api/v1/sentences)
// and, when asked, the built-in data set.
#include <charconv>

#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

namespace {

double Seconds(std::chrono::system_clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

Result<std::uint64_t> ParseJobId(const std::string& text) {
  std::uint64_t id = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (text.empty() || text.size() > 18 || ec != std::errc() || end != text.data() + text.size() || id == 0)
    return InvalidArgumentError("job_id '" + text + "' is not a job id (a positive integer)").WithDetail("field", "job_id");
  return id;
}

Result<bool> BoolMember(const nlohmann::json& object, const char* name, bool fallback) {
  if (!object.contains(name)) return fallback;
  if (!object[name].is_boolean())
    return InvalidArgumentError(std::string(name) + " must be true or false").WithDetail("field", name);
  return object[name].get<bool>();
}

}  // namespace

nlohmann::json JobJson(const pipeline::JobInfo& job) {
  auto when = [](const std::optional<std::chrono::system_clock::time_point>& t) {
    return t ? nlohmann::json(Seconds(*t)) : nlohmann::json();
  };
  return {{"job_id", job.id},
          {"state", pipeline::JobStateName(job.state)},
          {"progress", job.progress},
          {"step", job.step},
          {"kind", job.request.kind},
          {"signals", learning::SignalsName(job.request.signals)},
          {"builtin_data", job.request.builtin_data},
          {"labelled", job.request.labelled},
          {"activate", job.request.activate},
          {"max_epochs", job.request.max_epochs},
          {"created", Seconds(job.created)},
          {"started", when(job.started)},
          {"finished", when(job.finished)},
          {"error", job.error.empty() ? nlohmann::json() : nlohmann::json(job.error)},
          {"model", job.model_name.empty() ? nlohmann::json() : nlohmann::json(job.model_name)},
          {"labelled_episodes", job.labelled_episodes},
          {"builtin_episodes", job.builtin_episodes},
          {"test_accuracy", job.test_accuracy ? nlohmann::json(*job.test_accuracy) : nlohmann::json()},
          {"activated", job.activated}};
}

Result<Reply> StartTraining(const ApiRequest& request, pipeline::Engine& engine) {
  ANCHORING_ASSIGN_OR_RETURN(nlohmann::json body,
                             ParseJsonObject(request.body.empty() ? "{}" : request.body,
                                             {"kind", "signals", "builtin_data", "labelled", "activate", "max_epochs"}));
  pipeline::TrainRequest train;
  if (body.contains("kind")) {
    ANCHORING_ASSIGN_OR_RETURN(train.kind, StringMember(body, "kind"));
  }
  if (body.contains("signals")) {
    ANCHORING_ASSIGN_OR_RETURN(std::string signals, StringMember(body, "signals"));
    Result<learning::Signals> parsed = learning::ParseSignals(signals);
    if (!parsed.ok())
      return InvalidArgumentError("signals '" + signals + "' is not one of pos, vel, acc, pos+vel, pos+vel+acc")
          .WithDetail("field", "signals");
    train.signals = *parsed;
  }
  ANCHORING_ASSIGN_OR_RETURN(train.builtin_data, BoolMember(body, "builtin_data", train.builtin_data));
  ANCHORING_ASSIGN_OR_RETURN(train.labelled, BoolMember(body, "labelled", train.labelled));
  ANCHORING_ASSIGN_OR_RETURN(train.activate, BoolMember(body, "activate", train.activate));
  if (body.contains("max_epochs")) {
    const nlohmann::json& m = body["max_epochs"];
    if (!m.is_number_integer() || m.get<std::int64_t>() < 0 || m.get<std::int64_t>() > 10000)
      return InvalidArgumentError("max_epochs must be an integer from 0 (the model's own) to 10000")
          .WithDetail("field", "max_epochs");
    train.max_epochs = m.get<int>();
  }
  ANCHORING_ASSIGN_OR_RETURN(pipeline::JobInfo job, engine.StartTraining(train));
  Reply reply;
  reply.body = JobJson(job);
  reply.headers = {{"Location", "/api/v1/jobs/" + std::to_string(job.id)}};
  reply.status = 202;
  return reply;
}

Result<nlohmann::json> ListJobs(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  nlohmann::json jobs = nlohmann::json::array();
  for (const pipeline::JobInfo& job : engine.Jobs()) jobs.push_back(JobJson(job));
  return nlohmann::json{{"jobs", std::move(jobs)}};
}

Result<nlohmann::json> GetJob(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  ANCHORING_ASSIGN_OR_RETURN(std::uint64_t id, ParseJobId(request.params.at("job_id")));
  ANCHORING_ASSIGN_OR_RETURN(pipeline::JobInfo job, engine.Job(id));
  return JobJson(job);
}

Result<nlohmann::json> ListModels(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  const std::shared_ptr<const pipeline::ActionsSnapshot> actions = engine.actions();
  nlohmann::json active = {{"name", actions->model_name.empty() ? nlohmann::json() : nlohmann::json(actions->model_name)},
                           {"state", pipeline::ActionModelStateName(actions->model_state)},
                           {"kind", actions->model_kind.empty() ? nlohmann::json() : nlohmann::json(actions->model_kind)},
                           {"classes", actions->classes}};
  if (actions->model_state == pipeline::ActionModelState::kFailed) active["error"] = actions->model_error;
  nlohmann::json models = nlohmann::json::array();
  for (const pipeline::Engine::ModelFile& file : engine.ModelFiles()) {
    nlohmann::json m = {{"name", file.name}, {"path", file.path}};
    if (file.error.empty()) {
      m["kind"] = file.kind;
      m["classes"] = file.classes;
    } else {
      m["error"] = file.error;
    }
    models.push_back(std::move(m));
  }
  return nlohmann::json{{"active", std::move(active)}, {"models", std::move(models)}};
}

}  // namespace anchoring::server
