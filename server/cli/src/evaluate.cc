// anchord evaluate WHAT: measure anchord against the simulator's ground truth.
//
//   anchoring  (issue 5) runs N simulated scenarios (pour, stir, put, grate,
//              slice, cycling; seeds from --seed on, one more per round, as
//              `serve` plays them) through perception and anchoring, each with
//              a fresh Perceiver and Anchorer, and scores the anchors' identities
//              (pipeline::EvaluateAnchoring: CLEAR-MOT, fragmentations, IDF1,
//              false and hand anchors, category accuracy). Prints a Markdown
//              table, one row per scenario and a totals row, or with --json
//              one object: the totals (idf1, idp, idr, id_switches,
//              fragmentations, false_anchors, hand_anchors,
//              category_accuracy, mota, motp_m, ...) and a "scenarios" array
//              with the same per scenario, plus its objects and anchors.
//              Progress on stderr.
//   tracking   (issue 4) runs the contact scenarios (--actions, stir and
//              slice by default) for N seeds each, from --seed on, through the
//              Perceiver and scores how the track that first lies on each
//              object of interest keeps it (pipeline::EvaluateTracking: median
//              and max drift, frames lost, where a drifted track lay: on
//              its object, the hand, something else, or unseen; and in how
//              many of those frames its likelihood fit its estimate better
//              than the object's true pose; and where each track first
//              lost its object, pipeline::FirstLoss, with a summary over
//              the objects not kept). Prints a Markdown table, or with
//              --json one object with a "runs" array and a "losses" summary.
//   classifier (issue 4) the built-in classifier on clusters the segmenter
//              cuts from N scenarios it was not trained on (10 frames each,
//              seeds from --seed on), labelled by the truth: accuracy, and per
//              true category the recall and what the errors were read as.
// A thin edge over pipeline::EvaluateAnchoring, pipeline::EvaluateTracking
// and pipeline::SimulatedClassifierData.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "anchoring/affordance/feedback.h"
#include "anchoring/affordance/knowledge_base.h"
#include "anchoring/core/ground_truth.h"
#include "anchoring/perception/builtin_classifier.h"
#include "anchoring/perception/tracker.h"
#include "anchoring/pipeline/classifier_training.h"
#include "anchoring/pipeline/evaluation.h"
#include "anchoring/pipeline/tracking_evaluation.h"
#include "anchoring/sim/scenario.h"
#include "commands.h"
#include "config.h"
#include "learning_commands.h"

namespace anchoring::cli {

namespace {

using Json = nlohmann::ordered_json;

double Round(double x, double per_unit) { return std::round(x * per_unit) / per_unit; }

// The counts and rates of one scenario or of the totals, under the names the
// issue uses (idf1, id_switches, fragmentations, false_anchors, category_accuracy).
Json ScoresJson(const pipeline::IdentityScores& s) {
  return Json{{"idf1", Round(s.idf1(), 1e4)},
              {"idp", Round(s.idp(), 1e4)},
              {"idr", Round(s.idr(), 1e4)},
              {"id_switches", s.id_switches},
              {"fragmentations", s.fragmentations},
              {"false_anchors", s.false_anchors},
              {"hand_anchors", s.hand_anchors},
              {"hand_named_objects", s.hand_named_objects},
              {"category_accuracy", Round(s.category_accuracy(), 1e4)},
              {"mota", Round(s.mota(), 1e4)},
              {"motp_m", Round(s.motp_m(), 1e5)},
              {"frames", s.frames},
              {"truth_objects", s.truth_objects},
              {"anchors", s.anchors},
              {"truth_observations", s.truth_observations},
              {"anchor_observations", s.anchor_observations},
              {"hand_observations", s.hand_observations},
              {"matches", s.matches},
              {"misses", s.misses},
              {"false_positives", s.false_positives},
              {"duplicate_positives", s.duplicate_positives},
              {"false_positives_on_objects", s.false_positives_on_objects},
              {"misses_with_anchor_on", s.misses_with_anchor_on},
              {"idtp", s.idtp},
              {"idfp", s.idfp},
              {"idfn", s.idfn}};
}

Json ScenarioJson(const pipeline::ScenarioEvaluation& e) {
  Json j{{"scenario", e.scenario}, {"seed", e.seed}};
  j.update(ScoresJson(e.scores));
  j["perception_failures"] = e.perception_failures;
  j["merges"] = e.merges;
  j["relabels"] = e.relabels;
  j["seconds"] = Round(e.seconds, 100);
  Json objects = Json::array();
  for (const pipeline::ObjectIdentity& o : e.scores.objects) {
    Json anchors = Json::array();
    for (const AnchorId& a : o.anchors) anchors.push_back(a.value());
    objects.push_back(Json{{"object_id", o.object_id},
                           {"category", o.category},
                           {"frames", o.frames},
                           {"matched_frames", o.matched_frames},
                           {"id_switches", o.id_switches},
                           {"fragmentations", o.fragmentations},
                           {"anchors", anchors},
                           {"identity", o.identity.value()},
                           {"identity_frames", o.identity_frames}});
  }
  Json anchors = Json::array();
  for (const pipeline::AnchorIdentity& a : e.scores.anchor_identities) {
    Json matched = Json::object();
    for (const auto& [id, n] : a.matched_objects) matched[std::to_string(id)] = n;
    Json surface = Json::object();  // what it lies on: object ids, "hand", "none"
    for (const auto& [label, n] : a.surface_frames)
      surface[label == 0 ? "none" : label == FrameTruth::kOccluderLabel ? "hand" : std::to_string(label)] = n;
    anchors.push_back(Json{{"anchor_id", a.anchor_id.value()},
                           {"category", a.category},
                           {"frames", a.frames},
                           {"matched_frames", a.matched_frames},
                           {"hand_frames", a.hand_frames},
                           {"matched_objects", matched},
                           {"surface_frames", surface},
                           {"false_anchor", a.false_anchor},
                           {"hand_anchor", a.hand_anchor},
                           {"hand_named_object", a.hand_named_object}});
  }
  j["objects"] = objects;
  j["anchors_detail"] = anchors;
  return j;
}

std::string Fixed(double x, int digits) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", digits, x);
  return text;
}

std::string Row(const std::string& index, const std::string& scenario, const std::string& seed,
                const pipeline::IdentityScores& s, double seconds) {
  std::ostringstream row;
  row << "| " << index << " | " << scenario << " | " << seed << " | " << s.frames << " | " << s.truth_objects << " | "
      << s.anchors << " | " << Fixed(s.idf1(), 3) << " | " << Fixed(s.idp(), 3) << " | " << Fixed(s.idr(), 3) << " | "
      << Fixed(s.mota(), 3) << " | " << s.misses << " | " << s.false_positives << " | " << s.id_switches << " | "
      << s.fragmentations << " | " << s.false_anchors << " | " << s.hand_anchors << " (" << s.hand_named_objects
      << ") | " << Fixed(s.category_accuracy(), 3) << " | " << Fixed(seconds, 1) << " |\n";
  return row.str();
}

std::string Table(const pipeline::AnchoringEvaluation& e, double match_distance_m) {
  std::ostringstream out;
  out << "| # | scenario | seed | frames | objects | anchors | IDF1 | IDP | IDR | MOTA | FN | FP | ID switches | "
         "fragmentations | false anchors | hand anchors (named objects) | category accuracy | s |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < e.scenarios.size(); ++i) {
    const pipeline::ScenarioEvaluation& s = e.scenarios[i];
    out << Row(std::to_string(i + 1), s.scenario, std::to_string(s.seed), s.scores, s.seconds);
  }
  out << Row("", "**total**", "", e.totals, e.seconds);
  const double n = static_cast<double>(e.scenarios.size());
  out << "\nID switches per scenario " << Fixed(e.totals.id_switches / n, 2) << "; match distance "
      << match_distance_m << " m; IDF1 from summed IDTP " << e.totals.idtp << ", IDFP " << e.totals.idfp
      << ", IDFN " << e.totals.idfn << ". False positives " << e.totals.false_positives << ": "
      << e.totals.duplicate_positives << " within the match distance of an object another anchor took, "
      << e.totals.false_positives_on_objects << " lying on an object; misses " << e.totals.misses << ": "
      << e.totals.misses_with_anchor_on << " with an unmatched anchor on the object; hand observations ignored "
      << e.totals.hand_observations << ".\n";
  return out.str();
}

// The built-in classifier, cached in DATA_DIR/models (trained at first use).
// Returns the exit code when it cannot, having said why.
std::optional<int> BuiltinFromDataDir(const perception::SegmenterOptions& segmenter,
                                      std::shared_ptr<const perception::BuiltinClassifier>* out) {
  Result<std::shared_ptr<const perception::BuiltinClassifier>> builtin =
      pipeline::LoadOrTrainBuiltinClassifier(BuiltinClassifierPath(DefaultDataDir()), segmenter);
  if (!builtin.ok()) {
    std::cerr << "anchord evaluate: " << builtin.status().message() << "\n";
    return kExitFailure;
  }
  *out = *builtin;
  return std::nullopt;
}

// --classifier: builtin (BuiltinFromDataDir) or none (null). Returns the exit
// code when it cannot, having said why.
std::optional<int> ClassifierFromFlag(const std::string& flag, const perception::SegmenterOptions& segmenter,
                                      std::shared_ptr<const perception::Classifier>* out) {
  if (flag == "none") return std::nullopt;
  if (flag != "builtin") return UsageError("evaluate", "--classifier '" + flag + "' is not builtin or none");
  std::shared_ptr<const perception::BuiltinClassifier> builtin;
  if (const std::optional<int> failed = BuiltinFromDataDir(segmenter, &builtin)) return failed;
  *out = std::move(builtin);
  return std::nullopt;
}

Json DriftJson(const pipeline::DriftedFrames& d) {
  return {{"on_object", d.on_object},
          {"on_hand", d.on_hand},
          {"on_other", d.on_other},
          {"unseen", d.unseen},
          {"estimate_fits_better", d.estimate_fits_better}};
}

Json OnsetJson(const std::optional<pipeline::LossOnset>& onset) {
  if (!onset) return nullptr;
  return {{"frame", onset->frame},
          {"how", onset->how},
          {"visible_fraction", Round(onset->visible_fraction, 1000)},
          {"no_depth_fraction", Round(onset->no_depth_fraction, 1000)},
          {"step_m", Round(onset->step_m, 1e5)},
          {"held_before", onset->held_before},
          {"estimate_fits_better", onset->estimate_fits_better}};
}

// Where the objects not kept were first lost (pipeline::FirstLoss): by how
// much of the object showed then, whether their track was held just before,
// whether a third of what showed had no depth, whether the estimate fit
// better than the truth, and how.
struct Losses {
  int objects = 0, under_quarter = 0, under_half = 0, over_half = 0, held_before = 0, no_depth = 0,
      estimate_fits_better = 0;
  std::map<std::string, int> how;
  void Add(const pipeline::LossOnset& o) {
    ++objects;
    ++(o.visible_fraction < 0.25 ? under_quarter : o.visible_fraction < 0.5 ? under_half : over_half);
    held_before += o.held_before;
    no_depth += o.no_depth_fraction >= 1.0 / 3;
    estimate_fits_better += o.estimate_fits_better;
    ++how[o.how];
  }
  Json ToJson() const {
    return {{"objects", objects},        {"visible_under_0.25", under_quarter}, {"visible_0.25_to_0.5", under_half},
            {"visible_over_0.5", over_half}, {"held_before", held_before},      {"no_depth_over_a_third", no_depth},
            {"estimate_fits_better", estimate_fits_better}, {"how", how}};
  }
};

int RunTrackingEvaluation(const po::variables_map& vm) {
  int seeds = 0;
  std::uint64_t first_seed = 0;
  if (const std::optional<int> bad = ScenariosAndSeed(vm, 1000, " for tracking", &seeds, &first_seed)) return *bad;
  std::vector<std::string> actions;
  std::stringstream list(vm["actions"].as<std::string>());
  for (std::string a; std::getline(list, a, ',');) {
    const auto& names = sim::ScenarioNames();
    if (std::find(names.begin(), names.end(), a) == names.end())
      return UsageError("evaluate", "--actions: unknown scenario '" + a + "'; use pour, stir, put, grate or slice");
    actions.push_back(a);
  }
  if (actions.empty()) return UsageError("evaluate", "--actions names no scenario");
  pipeline::TrackingEvaluationOptions options;
  if (const std::optional<int> bad = TrackerFromFlag("evaluate", vm, &options.perceiver.tracker)) return *bad;
  const std::string classifier = vm["classifier"].as<std::string>();
  if (const std::optional<int> failed = ClassifierFromFlag(classifier, options.perceiver.segmenter, &options.classifier))
    return *failed;
  Json runs = Json::array();
  std::ostringstream table;
  table << "| scenario | seed | object | category | median drift (mm) | max (mm) | frames lost |\n"
        << "|---|---|---|---|---|---|---|\n";
  int kept = 0, objects = 0;
  pipeline::DriftedFrames drifted;
  Losses losses;
  // Each (action, seed) is its own run, on two threads (the reference
  // machine's cores); the report keeps their order.
  struct Job {
    std::string action;
    std::uint64_t seed = 0;
    std::optional<Result<pipeline::TrackingEvaluation>> result;
  };
  std::vector<Job> jobs;
  for (const std::string& action : actions)
    for (int i = 0; i < seeds; ++i) jobs.push_back({action, first_seed + static_cast<std::uint64_t>(i), std::nullopt});
  std::atomic<std::size_t> next{0};
  std::mutex log_mutex;
  auto work = [&] {
    for (std::size_t j; (j = next++) < jobs.size();) {
      pipeline::TrackingEvaluationOptions run = options;
      run.scenario = jobs[j].action;
      run.seed = jobs[j].seed;
      {
        const std::lock_guard<std::mutex> lock(log_mutex);
        std::cerr << "tracking: " << run.scenario << " seed " << run.seed << " ..." << std::endl;
      }
      try {
        jobs[j].result = pipeline::EvaluateTracking(run);
      } catch (const std::exception& e) {  // a programmer error: reported, as it would be on the main thread
        jobs[j].result = Result<pipeline::TrackingEvaluation>(InternalError(e.what()));
      }
    }
  };
  {
    std::vector<std::jthread> workers;
    for (int t = 0; t < kEvaluationThreads; ++t) workers.emplace_back(work);
  }
  for (Job& job : jobs) {
    const Result<pipeline::TrackingEvaluation>& e = *job.result;
    const std::string& action = job.action;
    if (!e.ok()) {
      std::cerr << "anchord evaluate: " << e.status().message() << "\n";
      return kExitFailure;
    }
    Json run{{"scenario", action}, {"seed", job.seed}, {"seconds", Round(e->seconds, 100)}};
    Json objs = Json::array();
    for (const pipeline::TrackedObject& o : e->objects) {
      ++objects;
      const bool ok = o.kept();
      kept += ok;
      drifted += o.drifted;
      if (!ok && o.onset) losses.Add(*o.onset);
      objs.push_back({{"object_id", o.object_id},
                      {"category", o.category},
                      {"tracked", o.tracked},
                      {"frames", o.frames},
                      {"scored_frames", o.scored_frames},
                      {"lost_frames", o.lost_frames},
                      {"relearnt_off_frames", o.relearnt_off_frames},
                      {"median_error_m", Round(o.median_error_m, 1e5)},
                      {"max_error_m", Round(o.max_error_m, 1e5)},
                      {"drifted_frames", DriftJson(o.drifted)},
                      {"onset", OnsetJson(o.onset)},
                      {"kept", ok}});
      table << "| " << action << " | " << job.seed << " | " << o.object_id << " | " << o.category << " | "
            << Fixed(o.median_error_m * 1000, 1) << " | " << Fixed(o.max_error_m * 1000, 1) << " | "
            << o.lost_frames << " of " << o.frames << " |\n";
    }
    run["objects"] = objs;
    runs.push_back(run);
  }
  if (vm.count("json")) {
    std::cout << Json{{"evaluate", "tracking"}, {"first_seed", first_seed}, {"seeds", seeds},
                      {"classifier", classifier}, {"tracker", vm["tracker"].as<std::string>()},
                      {"occluded_cost", options.perceiver.tracker.occluded_cost},
                      {"tracker_seed", options.perceiver.tracker.seed},
                      {"objects", objects}, {"kept", kept},
                      {"drifted_frames", DriftJson(drifted)},
                      {"losses", losses.ToJson()},
                      {"runs", runs}}
                     .dump()
              << "\n";
  } else {
    std::cout << table.str() << "\nKept (never lost, median drift <= " << pipeline::kKeptMedianDriftM * 1000
              << " mm): " << kept << " of " << objects << " objects.\n"
              << "Frames drifted over " << pipeline::kKeptMedianDriftM * 1000 << " mm, by where the track lay: "
              << "on its object " << drifted.on_object << ", on the hand " << drifted.on_hand << ", on something else "
              << drifted.on_other << ", unseen " << drifted.unseen << "; in " << drifted.estimate_fits_better
              << " of them the likelihood fits the track's estimate better than the true pose.\n"
              << "Where the " << losses.objects << " objects not kept were first lost: while under a quarter of the "
              << "object showed " << losses.under_quarter << ", a quarter to half " << losses.under_half
              << ", over half " << losses.over_half << "; the track held just before " << losses.held_before
              << "; a third or more of what showed without depth " << losses.no_depth
              << "; the estimate fitting better than the true pose " << losses.estimate_fits_better << ".\n";
  }
  return kExitOk;
}

// evaluate classifier: the built-in classifier (cached, as serve and the
// other evaluations use it) on clusters the real segmentation cuts out of
// scenarios it was not trained on (training uses seeds 1000 on), labelled by
// the truth as pipeline::SimulatedClassifierData labels its training set.
// Per true category: clusters, recall, and what the errors were read as. The
// hand and arm count as one category, "hand": an arm read as an object is
// anchored as one.
int RunClassifierEvaluation(const po::variables_map& vm) {
  pipeline::ClassifierDataOptions data_options;
  if (const std::optional<int> bad =
          ScenariosAndSeed(vm, 10000, "", &data_options.scenarios, &data_options.first_seed))
    return *bad;
  const std::uint64_t seed = data_options.first_seed;
  data_options.frames_per_scenario = 10;
  const pipeline::ClassifierDataOptions trained;  // what LoadOrTrainBuiltinClassifier trains on
  if (seed < trained.first_seed + trained.scenarios && seed + data_options.scenarios > trained.first_seed)
    std::cerr << "anchord evaluate: note: seeds " << trained.first_seed << "-" << trained.first_seed + trained.scenarios - 1
              << " are the classifier's training scenarios" << std::endl;
  std::shared_ptr<const perception::BuiltinClassifier> classifier;
  if (const std::optional<int> failed = BuiltinFromDataDir(data_options.segmenter, &classifier)) return *failed;
  const perception::BuiltinModel& model = classifier->model();
  std::cerr << "classifier: " << data_options.scenarios << " scenarios from seed " << seed << " ..." << std::endl;
  const Result<pipeline::ClassifierData> data = pipeline::SimulatedClassifierData(data_options);
  if (!data.ok()) {
    std::cerr << "anchord evaluate: " << data.status().message() << "\n";
    return kExitFailure;
  }
  struct Row {
    int clusters = 0, right = 0, confident_wrong = 0;
    std::map<std::string, int> read_as;  // the errors
  };
  std::map<std::string, Row> rows;
  for (const perception::BuiltinTrainingSample& sample : data->samples) {
    const Eigen::VectorXf p = perception::PredictBuiltin(model, sample.features);
    Eigen::Index best;
    const float top = p.maxCoeff(&best);
    const std::string& truth = data->categories[sample.label];
    const std::string& read = model.categories[best];
    Row& row = rows[truth];
    ++row.clusters;
    if (read == truth) {
      ++row.right;
    } else {
      ++row.read_as[read];
      row.confident_wrong += top >= 0.8f;
    }
  }
  const int n = static_cast<int>(data->samples.size());
  Json categories = Json::array();
  std::ostringstream table;
  table << "| category | clusters | recall | wrong with p >= 0.8 | read as |\n|---|---|---|---|---|\n";
  for (const auto& [name, row] : rows) {
    Json read_as = Json::object();
    std::string errors;
    for (const auto& [other, count] : row.read_as) {
      read_as[other] = count;
      errors += (errors.empty() ? "" : ", ") + other + " " + std::to_string(count);
    }
    const double recall = row.clusters ? static_cast<double>(row.right) / row.clusters : 0.0;
    categories.push_back({{"category", name},
                          {"clusters", row.clusters},
                          {"recall", Round(recall, 1e4)},
                          {"confident_wrong", row.confident_wrong},
                          {"read_as", read_as}});
    table << "| " << name << " | " << row.clusters << " | " << Fixed(recall, 3) << " | " << row.confident_wrong
          << " | " << errors << " |\n";
  }
  int right = 0;
  for (const auto& [name, row] : rows) right += row.right;
  const double accuracy = n ? static_cast<double>(right) / n : 0.0;
  if (vm.count("json")) {
    std::cout << Json{{"evaluate", "classifier"}, {"first_seed", seed}, {"scenarios", data_options.scenarios},
                      {"frames_per_scenario", data_options.frames_per_scenario}, {"clusters", n},
                      {"accuracy", Round(accuracy, 1e4)}, {"categories", categories}}
                     .dump()
              << "\n";
  } else {
    std::cout << table.str() << "\nAccuracy: " << Fixed(accuracy, 3) << " on " << n << " clusters.\n";
  }
  return kExitOk;
}

}  // namespace

// --scenarios, in [1, max] (for_what names the evaluation whose bound it
// is, when it has its own), and --seed; the usage error's exit code when
// either is bad.
std::optional<int> ScenariosAndSeed(const po::variables_map& vm, int max, const std::string& for_what, int* scenarios,
                                    std::uint64_t* seed) {
  *scenarios = vm["scenarios"].as<int>();
  if (*scenarios < 1 || *scenarios > max)
    return UsageError("evaluate", "--scenarios must be in [1, " + std::to_string(max) + "]" + for_what + ", not " +
                                      std::to_string(*scenarios));
  Result<std::uint64_t> parsed = ParseSeed(vm["seed"].as<std::string>());
  if (!parsed.ok()) return UsageError("evaluate", parsed.status().message());
  *seed = *parsed;
  return std::nullopt;
}

po::options_description EvaluateFlags() {
  po::options_description d;
  d.add_options()
      ("what", po::value<std::string>(), "what to evaluate (the first argument): anchoring, tracking, classifier, learning, complexity (Figure 7), "
       "real-actions or online-actions")
      ("scenarios", po::value<int>()->default_value(20),
       "scenarios to run, cycling pour, stir, put, grate, slice; tracking: seeds per action")
      ("actions", po::value<std::string>()->default_value("stir,slice"), "tracking: scenarios, comma-separated")
      ("seed", po::value<std::string>()->default_value("1"), "the first round's seed; each round takes the next")
      ("json", "print one JSON object instead of the Markdown table")
      ("tracker", po::value<std::string>()->default_value("annealed"),
       "tracking, anchoring, online-actions: the particle filters, annealed (the daemon's: "
       "perception::TrackerOptions::Annealed) or single (weighed once a frame)")
      ("occluded-cost", po::value<double>(),
       "tracking, anchoring, online-actions: the cost of an occluded model point in the filters' likelihood "
       "(perception::TrackerOptions::occluded_cost; default the filter's, 2)")
      ("tracker-seed", po::value<long long>(),
       "tracking, anchoring, online-actions: the seed of the filters' random draws "
       "(perception::TrackerOptions::seed; default 1), to tell a change from the draws' noise")
      ("classifier", po::value<std::string>()->default_value("builtin"),
       "category classifier: builtin (cached in DATA_DIR/models, trained at first use) or none")
      ("max-frames", po::value<int>()->default_value(0), "frames per scenario from its start; 0: whole scenarios")
      ("match-distance", po::value<double>()->default_value(0.05, "0.05"), "metres within which an anchor matches an object")
      ("min-visible-pixels", po::value<int>()->default_value(200),
       "an object counts in a frame when this many of its pixels have depth")
      ("feedback", po::value<std::string>()->default_value("off"),
       "anchoring: on: recognised actions and ConceptNet repair the anchors (paper 4.4; needs the action model, "
       "--model-files or the built-in one, and uses the ConceptNet base in --db when it has edges)")
      ("db", po::value<std::string>(), "anchoring --feedback on: the database with the imported ConceptNet base "
       "(default DATA_DIR/anchord.db, the one serve uses)")
      ("occlusion", po::value<double>()->default_value(0.0, "0"),
       "anchoring: seconds the person's other hand holds a towel over the moved object, to break its track (0: none)")
      ("include-hand", "count the hand and arm as one more object (default: anchors on it are counted apart)")
      ("data", po::value<std::string>(), "learning: the data set (anchord dataset build)")
      ("models", po::value<std::string>()->default_value("hmm,crbm,lstm"), "learning: models to train")
      ("signals", po::value<std::string>()->default_value("all"),
       "learning: inputs, comma-separated (pos, vel, acc, pos+vel, pos+vel+acc) or all")
      ("splits", po::value<std::string>()->default_value("random,by-scenario"), "learning: random, by-scenario")
      ("max-epochs", po::value<int>()->default_value(0), "learning: epoch cap per fit; 0: each model's default")
      ("take", po::value<std::string>(), "real-actions: a KIT bimacs take's 3d_objects folder")
      ("truth", po::value<std::string>(), "real-actions: the take's ground-truth segmentation (take_N.json)")
      ("model-files", po::value<std::string>(), "real-actions: model files, comma-separated (anchord train --out); online-actions: one (default: the built-in)");
  return d;
}

int RunEvaluate(const po::variables_map& vm) {
  if (!vm.count("what")) return UsageError("evaluate", "say what to evaluate, e.g. 'anchord evaluate anchoring'");
  const std::string what = vm["what"].as<std::string>();
  if (what == "learning") return RunLearningEvaluation(vm);
  if (what == "real-actions") return RunRealActionsEvaluation(vm);
  if (what == "complexity") return RunComplexityEvaluation(vm);
  if (what == "online-actions") return RunOnlineActionsEvaluation(vm);
  if (what == "tracking") return RunTrackingEvaluation(vm);
  if (what == "classifier") return RunClassifierEvaluation(vm);
  if (what != "anchoring")
    return UsageError("evaluate", "unknown evaluation '" + what +
                                      "'; use anchoring, tracking, classifier, learning, complexity, real-actions or online-actions");
  pipeline::AnchoringEvaluationOptions options;
  if (const std::optional<int> bad = ScenariosAndSeed(vm, 10000, "", &options.scenarios, &options.first_seed))
    return *bad;
  if (const std::optional<int> bad = TrackerFromFlag("evaluate", vm, &options.perceiver.tracker)) return *bad;
  options.max_frames = vm["max-frames"].as<int>();
  if (options.max_frames < 0)
    return UsageError("evaluate", "--max-frames must be 0 or more, not " + std::to_string(options.max_frames));
  options.match_distance_m = vm["match-distance"].as<double>();
  if (!(options.match_distance_m > 0 && options.match_distance_m <= 1))
    return UsageError("evaluate", "--match-distance must be in (0, 1] metres");
  options.min_visible_pixels = vm["min-visible-pixels"].as<int>();
  if (options.min_visible_pixels < 1)
    return UsageError("evaluate", "--min-visible-pixels must be at least 1, not " +
                                      std::to_string(options.min_visible_pixels));
  options.include_hand = vm.count("include-hand") > 0;
  options.scenario.occlusion_s = vm["occlusion"].as<double>();
  if (!(options.scenario.occlusion_s >= 0 && options.scenario.occlusion_s <= 5))
    return UsageError("evaluate", "--occlusion must be in [0, 5] seconds");
  const std::string classifier = vm["classifier"].as<std::string>();
  if (const std::optional<int> failed = ClassifierFromFlag(classifier, options.perceiver.segmenter, &options.classifier))
    return *failed;
  const std::string feedback = vm["feedback"].as<std::string>();
  if (feedback != "on" && feedback != "off")
    return UsageError("evaluate", "--feedback must be on or off, not '" + feedback + "'");
  std::unique_ptr<affordance::KnowledgeBase> conceptnet;
  std::uint64_t conceptnet_edges = 0;
  if (feedback == "on") {
    Result<std::shared_ptr<const learning::LoadedModel>> model =
        LoadActionModel(vm, options.classifier, DefaultDataDir());
    if (!model.ok()) {
      std::cerr << "anchord evaluate: " << model.status().message() << "\n";
      return kExitFailure;
    }
    options.feedback_model = *model;
    const std::string db = vm.count("db") ? vm["db"].as<std::string>() : DefaultDataDir() + "/anchord.db";
    if (std::filesystem::exists(db)) {
      Result<std::unique_ptr<affordance::KnowledgeBase>> kb = affordance::KnowledgeBase::Open(db);
      if (!kb.ok()) {
        std::cerr << "anchord evaluate: " << kb.status().message() << "\n";
        return kExitFailure;
      }
      conceptnet = std::move(kb).value();
      conceptnet_edges = conceptnet->EdgeCount().value_or(0);
    }
    if (conceptnet_edges > 0) options.knowledge = affordance::CommonSenseOf(*conceptnet);
    std::cerr << "feedback on: " << options.feedback_model->classes.size() << "-action model, ConceptNet base with "
              << conceptnet_edges << " edges" << (conceptnet_edges ? "" : " (none: the action model alone decides)")
              << std::endl;
  }
  options.on_scenario_start = [&options](int i, int n, const sim::Scenario& s) {
    int frames = s.FrameCount(options.fps);
    if (options.max_frames > 0) frames = std::min(frames, options.max_frames);
    std::cerr << "scenario " << i + 1 << "/" << n << ": " << s.name() << " seed " << s.seed() << ", " << frames
              << " frames ..." << std::endl;
  };
  options.on_scenario_done = [](int i, int n, const pipeline::ScenarioEvaluation& e) {
    std::cerr << "scenario " << i + 1 << "/" << n << ": IDF1 " << Fixed(e.scores.idf1(), 3) << ", "
              << e.scores.id_switches << " ID switches, " << e.scores.anchors << " anchors, " << e.merges
              << " merges, " << e.relabels << " relabels, " << Fixed(e.seconds, 1) << " s" << std::endl;
  };

  const Result<pipeline::AnchoringEvaluation> evaluation = pipeline::EvaluateAnchoring(options);
  if (!evaluation.ok()) {
    std::cerr << "anchord evaluate: " << evaluation.status().message() << "\n";
    return kExitFailure;
  }
  if (vm.count("json")) {
    Json out{{"evaluate", "anchoring"},
             {"scenario_count", evaluation->scenarios.size()},
             {"first_seed", options.first_seed},
             {"classifier", classifier},
             {"tracker", vm["tracker"].as<std::string>()},
             {"occluded_cost", options.perceiver.tracker.occluded_cost},
             {"tracker_seed", options.perceiver.tracker.seed},
             {"match_distance_m", options.match_distance_m},
             {"min_visible_pixels", options.min_visible_pixels},
             {"include_hand", options.include_hand},
             {"occlusion_s", options.scenario.occlusion_s},
             {"feedback", feedback},
             {"conceptnet_edges", conceptnet_edges},
             {"max_frames", options.max_frames}};
    out.update(ScoresJson(evaluation->totals));
    out["merges"] = evaluation->merges;
    out["relabels"] = evaluation->relabels;
    out["id_switches_per_scenario"] =
        Round(static_cast<double>(evaluation->totals.id_switches) / evaluation->scenarios.size(), 1e4);
    out["seconds"] = Round(evaluation->seconds, 100);
    Json scenarios = Json::array();
    for (const pipeline::ScenarioEvaluation& e : evaluation->scenarios) scenarios.push_back(ScenarioJson(e));
    out["scenarios"] = scenarios;
    std::cout << out.dump() << "\n";
  } else {
    std::cout << Table(*evaluation, options.match_distance_m);
    if (feedback == "on")
      std::cout << "\nFeedback on: " << evaluation->merges << " merges, " << evaluation->relabels << " relabels.\n";
  }
  return kExitOk;
}

}  // namespace anchoring::cli
