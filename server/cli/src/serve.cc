// anchord serve: build the Engine and the Server, run until SIGINT or SIGTERM.
#include <array>
#include <atomic>
#include <future>
#include <thread>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <sstream>
#include <filesystem>
#include <iostream>
#include <pthread.h>

#include "anchoring/core/log.h"
#include "anchoring/perception/dnn_classifier.h"
#include "anchoring/pipeline/action_model_training.h"
#include "anchoring/pipeline/classifier_training.h"
#include "anchoring/pipeline/engine.h"
#include "anchoring/pipeline/source_factory.h"
#include "anchoring/server/server.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

namespace {

struct ServeConfig {
  std::string source;
  std::uint64_t seed = 1;  // the sim's first seed
  sensor::RecordedSourceOptions recorded;
  sensor::PlaybackOptions playback;
  server::ServerOptions server;
  std::string data_dir;
  std::string db;
  LogLevel log_level = LogLevel::kInfo;
  std::string classifier = "builtin";  // builtin, dnn or none
  perception::DnnClassifierOptions dnn;
  bool track = true;
  std::string tracker_name = "annealed";  // --tracker
  perception::TrackerOptions tracker = perception::TrackerOptions::Annealed();
  std::string actions = "builtin";  // builtin, none, or a model file
  bool conceptnet_offline = false;
  std::string conceptnet_url;
  bool feedback = true;
};

// "104,117,123": the per-channel mean the network subtracts, in its channel order.
Result<std::array<double, 3>> ParseMean(const std::string& text) {
  std::array<double, 3> mean{};
  std::istringstream in(text);
  char comma = ',';
  for (int i = 0; i < 3; ++i) {
    if ((i > 0 && !(in >> comma && comma == ',')) || !(in >> mean[i]) || !std::isfinite(mean[i]))
      return InvalidArgumentError("--dnn-mean '" + text + "' is not three numbers, such as 104,117,123");
  }
  if (!(in >> std::ws).eof()) return InvalidArgumentError("--dnn-mean '" + text + "' has more than three numbers");
  return mean;
}

Result<LogLevel> ParseLogLevel(const std::string& text) {
  if (text == "debug") return LogLevel::kDebug;
  if (text == "info") return LogLevel::kInfo;
  if (text == "warning") return LogLevel::kWarning;
  if (text == "error") return LogLevel::kError;
  return InvalidArgumentError("--log-level '" + text + "' is not debug, info, warning or error");
}

Result<ServeConfig> ServeConfigFrom(const po::variables_map& vm) {
  ServeConfig c;
  c.source = vm["source"].as<std::string>();
  ANCHORING_ASSIGN_OR_RETURN(c.seed, ParseSeed(vm["seed"].as<std::string>()));
  ANCHORING_ASSIGN_OR_RETURN(c.playback.rate, sensor::Rate::Parse(vm["rate"].as<std::string>()));
  c.playback.loop = vm.count("loop") > 0;
  c.recorded.fps = vm["fps"].as<double>();
  if (!(c.recorded.fps > 0 && c.recorded.fps <= 1000))
    return InvalidArgumentError("--fps must be in (0, 1000], not " + std::to_string(c.recorded.fps));
  c.recorded.depth_scale = vm["depth-scale"].as<double>();
  if (!(c.recorded.depth_scale > 0)) return InvalidArgumentError("--depth-scale must be positive");
  if (vm.count("intrinsics")) {
    ANCHORING_ASSIGN_OR_RETURN(Intrinsics k, ParseIntrinsics(vm["intrinsics"].as<std::string>()));
    c.recorded.intrinsics = k;
  }
  const int port = vm["port"].as<int>();
  if (port < 0 || port > 65535) return InvalidArgumentError("--port must be in [0, 65535], not " + std::to_string(port));
  c.server.port = static_cast<std::uint16_t>(port);
  c.server.bind_address = vm["bind"].as<std::string>();
  c.server.threads = vm["http-threads"].as<int>();
  if (c.server.threads < 1 || c.server.threads > 64) return InvalidArgumentError("--http-threads must be in [1, 64]");
  c.server.version = ANCHORING_VERSION;
  // The token: the flag (or config key), else $ANCHORD_TOKEN. Server::Start
  // checks its syntax and refuses a non-loopback --bind without one.
  if (vm.count("token")) {
    c.server.token = vm["token"].as<std::string>();
  } else if (const char* env = std::getenv("ANCHORD_TOKEN"); env != nullptr) {
    c.server.token = env;
  }
  c.server.rate_limit = vm["rate-limit"].as<double>();
  c.server.rate_burst = vm["rate-burst"].as<double>();
  c.server.web_root = vm["web-root"].as<std::string>();
  if (!c.server.web_root.empty() && !std::filesystem::is_directory(c.server.web_root)) {
    // A folder the user named must exist; the default (the source tree's
    // web/) may not, where the binary was installed without the source.
    if (!vm["web-root"].defaulted())
      return InvalidArgumentError("--web-root '" + c.server.web_root +
                                  "' is not a folder (the dashboard's files, web/ in the source tree; '' serves none)");
    LOG_WARNING << "no dashboard: " << c.server.web_root
                << " is not a folder; give --web-root DIR (a copy of the source tree's web/) to serve it";
    c.server.web_root.clear();
  }
  ANCHORING_RETURN_IF_ERROR(server::CheckServerOptions(c.server));  // before the long start-up
  c.data_dir = vm.count("data-dir") ? vm["data-dir"].as<std::string>() : DefaultDataDir();
  c.db = vm.count("db") ? vm["db"].as<std::string>() : c.data_dir + "/anchord.db";
  ANCHORING_ASSIGN_OR_RETURN(c.log_level, ParseLogLevel(vm["log-level"].as<std::string>()));
  c.classifier = vm["classifier"].as<std::string>();
  if (c.classifier != "builtin" && c.classifier != "dnn" && c.classifier != "none")
    return InvalidArgumentError("--classifier '" + c.classifier + "' is not builtin, dnn or none");
  if (c.classifier == "dnn") {
    if (!vm.count("dnn-model") || !vm.count("dnn-labels"))
      return InvalidArgumentError("--classifier dnn needs --dnn-model and --dnn-labels");
    c.dnn.model = vm["dnn-model"].as<std::string>();
    c.dnn.labels = vm["dnn-labels"].as<std::string>();
    if (vm.count("dnn-config")) c.dnn.config = vm["dnn-config"].as<std::string>();
    c.dnn.input_width = c.dnn.input_height = vm["dnn-size"].as<int>();
    c.dnn.swap_rb = vm.count("dnn-swap-rb") > 0;
    c.dnn.scale = vm["dnn-scale"].as<double>();
    ANCHORING_ASSIGN_OR_RETURN(c.dnn.mean, ParseMean(vm["dnn-mean"].as<std::string>()));
  }
  c.track = vm.count("no-tracking") == 0;
  c.tracker_name = vm["tracker"].as<std::string>();
  ANCHORING_RETURN_IF_ERROR(TrackerNamed(c.tracker_name, &c.tracker));
  c.actions = vm["actions"].as<std::string>();
  if (c.actions.empty()) return InvalidArgumentError("--actions is empty; give builtin, none or a model file");
  if (c.actions != "builtin" && c.actions != "none" && !std::filesystem::is_regular_file(c.actions))
    return InvalidArgumentError("--actions '" + c.actions + "' is not builtin, none or a model file (anchord train)");
  c.conceptnet_offline = vm.count("conceptnet-offline") > 0;
  c.feedback = vm.count("no-feedback") == 0;
  c.conceptnet_url = vm["conceptnet-url"].as<std::string>();
  if (c.conceptnet_url.rfind("http://", 0) != 0 && c.conceptnet_url.rfind("https://", 0) != 0)
    return InvalidArgumentError("--conceptnet-url '" + c.conceptnet_url + "' is not an http:// or https:// URL");
  return c;
}

}  // namespace

po::options_description ServeFlags() {
  po::options_description d;
  d.add_options()
      ("source", po::value<std::string>()->default_value("sim"),
       "where frames come from:\n"
       "  sim[:SCENARIO,...]  the simulated kitchen, endless (pour,stir,put,grate,slice)\n"
       "  pcd:PATH[,PATH...]  organized .pcd files or folders\n"
       "  images:DIR  TUM RGB-D or PCL TIFF image pairs\n"
       "  detections:DIR  KIT bimacs 3d_objects JSON\n"
       "  openni2[:DEVICE]  live Asus Xtion / Kinect")
      ("seed", po::value<std::string>()->default_value("1"), "the sim's first seed; each round of scenarios takes the next")
      ("rate", po::value<std::string>()->default_value("realtime"),
       "playback of recorded sources: realtime, max, or frames per second")
      ("loop", "replay a recorded source from its start when it ends")
      ("fps", po::value<double>()->default_value(30.0), "frame rate of recordings whose file names carry no time")
      ("intrinsics", po::value<std::string>(), "fx,fy,cx,cy in pixels; overrides what the source reads or estimates")
      ("depth-scale", po::value<double>()->default_value(5000.0), "TUM depth PNG units per metre")
      ("port", po::value<int>()->default_value(8080), "HTTP port (0 picks a free one)")
      ("bind", po::value<std::string>()->default_value("127.0.0.1"), "address to listen on")
      ("http-threads", po::value<int>()->default_value(1), "threads serving HTTP")
      ("token", po::value<std::string>(),
       "writes (POST, PUT, PATCH, DELETE) need 'Authorization: Bearer TOKEN' (16-256 printable characters); "
       "default $ANCHORD_TOKEN; a --bind that is not loopback needs one. Prefer the variable or the config file: "
       "flags show in ps")
      ("rate-limit", po::value<double>()->default_value(50),
       "requests per second per client address not on loopback; 0 turns the limit off (429 with Retry-After beyond)")
      ("rate-burst", po::value<double>()->default_value(100), "requests at once per client address")
      ("web-root", po::value<std::string>()->default_value(ANCHORING_WEB_ROOT),
       "the web dashboard's folder, served at / ('' serves none)")
      ("data-dir", po::value<std::string>(), "where anchord keeps its files (default $XDG_DATA_HOME/anchord)")
      ("db", po::value<std::string>(), "the SQLite history database (default DATA_DIR/anchord.db; '' keeps none)")
      ("log-level", po::value<std::string>()->default_value("info"), "debug, info, warning or error")
      ("classifier", po::value<std::string>()->default_value("builtin"),
       "category classifier: builtin (trained on the simulated kitchen at first start, cached in DATA_DIR/models), "
       "dnn (an ImageNet network you supply), or none")
      ("dnn-model", po::value<std::string>(), "--classifier dnn: the .onnx or .caffemodel file")
      ("dnn-config", po::value<std::string>(), "--classifier dnn: the Caffe .prototxt (not for ONNX)")
      ("dnn-labels", po::value<std::string>(), "--classifier dnn: labels, one per line or synset_words.txt")
      ("dnn-size", po::value<int>()->default_value(224), "--classifier dnn: input width and height")
      ("dnn-mean", po::value<std::string>()->default_value("104,117,123"), "--classifier dnn: per-channel mean")
      ("dnn-scale", po::value<double>()->default_value(1.0), "--classifier dnn: scale after the mean")
      ("dnn-swap-rb", "--classifier dnn: the network takes RGB (most ONNX models)")
      ("no-tracking", "percepts are the segmented clusters only, without particle filters")
      ("tracker", po::value<std::string>()->default_value("annealed"),
       "the particle filters: annealed (weighed in 3 layers a frame, each model point against its best match "
       "in 3x3 pixels: README, Perception) or single (weighed once, each point against its pixel)")
      ("actions", po::value<std::string>()->default_value("builtin"),
       "online action recognition: builtin (an LSTM trained on the simulated kitchen, in the background at first "
       "start, about 15 min, cached in DATA_DIR/models), none, or a model file from anchord train")
      ("conceptnet-url", po::value<std::string>()->default_value(affordance::kConceptNetPublicApi),
       "the ConceptNet 5 web API asked for affordances, queries and relatedness when the cache (in --db) has no "
       "fresh answer; answers come from upstream, the cache or the offline base (X-Anchord-Source says which)")
      ("conceptnet-offline", "never ask the ConceptNet web API: answer from the cache and the offline base "
       "(anchord conceptnet import) only")
      ("no-feedback", "recognised actions do not repair anchors (no merges, no relabels; paper 4.4)")
      ("config", po::value<std::string>(), "a JSON file with any of these flags as keys");
  return d;
}

int RunServe(const po::variables_map& vm) {
  Result<ServeConfig> parsed = ServeConfigFrom(vm);
  if (!parsed.ok()) return UsageError("serve", parsed.status().message());
  const ServeConfig& config = *parsed;
  SetLogLevel(config.log_level);

  // Block the stop signals before any thread starts, so that every thread
  // inherits the mask and only sigwait() below receives them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  // One thread waits for them from now on. Start-up can take a while (the
  // built-in classifier trains at first start): a stop signal then ends the
  // process at once, as nothing is running yet; afterwards it wakes main,
  // which stops the server and the engine in order.
  // Static: the detached waiter may outlive this function's frame.
  static std::atomic<bool> started{false};
  static std::promise<int> stop_signal;
  static sigset_t waited;
  waited = stop_signals;
  std::thread signal_waiter([] {
    int signal_number = 0;
    sigwait(&waited, &signal_number);
    if (!started.load()) {
      LOG_INFO << "received " << (signal_number == SIGINT ? "SIGINT" : "SIGTERM") << " while starting; exiting";
      std::_Exit(kExitOk);
    }
    stop_signal.set_value(signal_number);
  });
  signal_waiter.detach();  // it ends with its one signal, or with the process
  std::signal(SIGPIPE, SIG_IGN);

  Result<std::unique_ptr<sensor::FrameSource>> source =
      pipeline::MakeFrameSource(config.source, config.recorded, config.seed);
  if (!source.ok()) return UsageError("serve", source.status().message());
  SystemClock clock;
  pipeline::EngineOptions engine_options;
  engine_options.playback = config.playback;
  engine_options.db_path = config.db;
  engine_options.conceptnet_db = config.db;  // the offline ConceptNet base and the cache share the history's file
  engine_options.conceptnet_url = config.conceptnet_url;
  engine_options.conceptnet_offline = config.conceptnet_offline;
  engine_options.feedback = config.feedback;
  engine_options.perceiver.track = config.track;
  engine_options.perceiver.tracker = config.tracker;
  if (config.classifier == "builtin") {
    const std::filesystem::path model = BuiltinClassifierPath(config.data_dir);
    const perception::SegmenterOptions segmenter = engine_options.perceiver.segmenter;
    engine_options.make_classifier = [model, segmenter]() -> Result<std::shared_ptr<const perception::Classifier>> {
      ANCHORING_ASSIGN_OR_RETURN(auto classifier, pipeline::LoadOrTrainBuiltinClassifier(model, segmenter));
      return std::shared_ptr<const perception::Classifier>(std::move(classifier));
    };
  } else if (config.classifier == "dnn") {
    const perception::DnnClassifierOptions dnn = config.dnn;
    engine_options.make_classifier = [dnn]() -> Result<std::shared_ptr<const perception::Classifier>> {
      ANCHORING_ASSIGN_OR_RETURN(auto classifier, perception::LoadDnnClassifier(dnn));
      return std::shared_ptr<const perception::Classifier>(std::move(classifier));
    };
  }
  // Training jobs (POST /api/v1/models/train) save beside the built-in model,
  // and may add its data set to the user's labelled episodes.
  {
    std::filesystem::path builtin = BuiltinActionModelPath(config.data_dir, config.tracker_name);
    engine_options.models_dir = builtin.parent_path().string();
    engine_options.builtin_dataset = builtin.replace_extension(".dataset.json").string();
  }
  engine_options.action_model_name = config.actions;
  if (config.actions == "builtin") {
    const std::filesystem::path model = BuiltinActionModelPath(config.data_dir, config.tracker_name);
    const perception::PerceiverOptions perceiver = engine_options.perceiver;
    engine_options.make_action_model = [model, perceiver](std::shared_ptr<const perception::Classifier> classifier,
                                                          std::stop_token stop)
        -> Result<std::shared_ptr<const learning::LoadedModel>> {
      pipeline::BuiltinActionModelOptions options;
      options.dataset.perceiver = perceiver;
      options.dataset.classifier = std::move(classifier);
      options.dataset.stop = stop;
      options.progress = [](const std::string& line) { LOG_INFO << line; };
      return pipeline::LoadOrTrainBuiltinActionModel(model, options);
    };
  } else if (config.actions != "none") {
    const std::filesystem::path model = config.actions;
    engine_options.make_action_model = [model](std::shared_ptr<const perception::Classifier>, std::stop_token)
        -> Result<std::shared_ptr<const learning::LoadedModel>> {
      ANCHORING_ASSIGN_OR_RETURN(learning::LoadedModel loaded, learning::LoadModel(model));
      return std::make_shared<const learning::LoadedModel>(std::move(loaded));
    };
  }
  if (const auto folder = std::filesystem::path(config.db).parent_path(); !config.db.empty() && !folder.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(folder, ec);
    if (ec) {
      std::cerr << "anchord serve: cannot create the folder of --db '" << config.db << "': " << ec.message() << "\n";
      return kExitFailure;
    }
  }
  Result<std::unique_ptr<pipeline::Engine>> engine =
      pipeline::Engine::Open(std::move(source).value(), engine_options, clock);
  if (!engine.ok()) {
    std::cerr << "anchord serve: " << engine.status().message() << "\n";
    return kExitFailure;
  }
  server::Server http(config.server, **engine);
  if (Status s = http.Start(); !s.ok()) {
    std::cerr << "anchord serve: " << s.message() << "\n";
    return kExitFailure;
  }
  LOG_INFO << "anchord " << ANCHORING_VERSION << " source=" << (*engine)->status().source << " db=" << config.db;
  (*engine)->Start();

  started = true;
  const int signal_number = stop_signal.get_future().get();
  LOG_INFO << "received " << (signal_number == SIGINT ? "SIGINT" : "SIGTERM") << ", stopping";
  http.Stop();
  (*engine)->Stop();
  LOG_INFO << "stopped";
  return kExitOk;
}

}  // namespace anchoring::cli
