// Checkpoints: the container refuses damaged files; a run resumed from a checkpoint writes
// history.csv and summary.json byte for byte as the uninterrupted run; SIGINT and SIGTERM save
// a checkpoint and exit with 130 and 143.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "checkpoint_helpers.hpp"
#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "sample/sample_cache.hpp"
#include "sample/sample_file.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace fs = std::filesystem;
using namespace satdem;
using namespace satdem::testing;

namespace {

std::string expect_input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return {};
}

std::string sample_container() {
  io::ByteWriter a, b;
  a.put<double>(1.5);
  a.put_string("hello");
  a.put_vector(std::vector<Vec3>{Vec3(1, 2, 3), Vec3(4, 5, 6)});
  b.put_flag(true);
  return io::encode_checkpoint({{"a", a.take()}, {"b", b.take()}});
}

/// The outputs that must not depend on an interruption.
void expect_same_outputs(const fs::path& reference, const fs::path& resumed) {
  for (const char* f : {"history.csv", "summary.json", "spheres.pvd", "pore_pressure.csv"}) {
    // pore_pressure.csv: the shipped scenarios' per-sphere pore water (its pairs and its rows so
    // far are in the checkpoint)
    if (std::string(f) == "pore_pressure.csv" && !fs::exists(reference / f)) continue;
    const std::string want = read_file(reference / f), got = read_file(resumed / f);
    EXPECT_FALSE(want.empty()) << f;
    EXPECT_TRUE(want == got) << f << " differs between " << reference << " and " << resumed;
  }
}

pid_t spawn_satdem(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    std::string bin = SATDEM_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

}  // namespace

TEST(CheckpointContainer, RoundTrip) {
  const std::string file = sample_container();
  EXPECT_EQ(file.substr(0, 8), "SATDEMCK");
  const auto sections = io::decode_checkpoint(file, "x.ckpt");
  ASSERT_EQ(sections.size(), 2u);
  io::ByteReader a = io::section_reader(sections, "a", "x.ckpt");
  EXPECT_EQ(a.get<double>("d"), 1.5);
  EXPECT_EQ(a.get_string("s"), "hello");
  const auto v = a.get_vector<Vec3>("v");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[1], Vec3(4, 5, 6));
  a.expect_end();
  io::ByteReader b = io::section_reader(sections, "b", "x.ckpt");
  EXPECT_TRUE(b.get_flag("f"));
  EXPECT_NE(expect_input_error([&] { b.get<double>("beyond"); }).find("truncated"),
            std::string::npos);
  EXPECT_NE(expect_input_error([&] {
              io::section_reader(sections, "c", "x.ckpt");
            }).find("no section 'c'"),
            std::string::npos);
}

TEST(CheckpointContainer, SameHashAsTheSampleFile) {
  for (const std::string& s :
       std::vector<std::string>{"", "a", "satdem", std::string(1000, '\xff')})
    EXPECT_EQ(io::fnv1a64(s), sample::fnv1a64(s));
}

TEST(CheckpointContainer, DamagedFilesAreRefusedWithWhatIsWrong) {
  const std::string good = sample_container();
  struct Case {
    std::string name, bytes, message;
  };
  std::vector<Case> cases;
  std::string flipped = good;
  flipped[io::kCheckpointHeaderSize + 5] ^= 0x10;
  cases.push_back({"flipped byte", flipped, "checksum mismatch"});
  cases.push_back({"truncated payload", good.substr(0, good.size() - 7), "truncated"});
  cases.push_back({"truncated header", good.substr(0, 20), "truncated"});
  cases.push_back({"empty", "", "wrong magic"});
  std::string magic = good;
  magic[0] = 'X';
  cases.push_back({"wrong magic", magic, "not a satdem checkpoint (wrong magic"});
  std::string version = good;
  version[8] = 9;
  cases.push_back({"wrong version", version, "unsupported checkpoint format version 9"});
  cases.push_back({"trailing bytes", good + "extra", "bytes after the declared payload"});
  std::string sections = good;
  sections[12] = 3;  // declares three sections, holds two
  cases.push_back({"section count", sections, "truncated"});
  for (const auto& c : cases) {
    const std::string what =
        expect_input_error([&] { io::decode_checkpoint(c.bytes, "run/x.ckpt"); });
    EXPECT_NE(what.find("run/x.ckpt"), std::string::npos) << c.name << ": " << what;
    EXPECT_NE(what.find(c.message), std::string::npos) << c.name << ": " << what;
  }
}

TEST(CheckpointEveryOption, StepsOrSeconds) {
  EXPECT_EQ(parse_checkpoint_every("500").steps, 500);
  EXPECT_EQ(parse_checkpoint_every("300s").seconds, 300.0);
  EXPECT_EQ(parse_checkpoint_every("0.5s").seconds, 0.5);
  EXPECT_FALSE(parse_checkpoint_every("0").enabled());
  for (const char* bad : {"", "s", "abc", "-5", "5m", "1e3", "0s", "1.5", "99999999999999999999"})
    EXPECT_NE(expect_input_error([&] { parse_checkpoint_every(bad); }).find("--checkpoint-every"),
              std::string::npos)
        << bad;
}

// Runs through the binary with one thread, the resumed run from the last periodic checkpoint
// copied into a fresh directory.
TEST(Resume, ByteIdenticalToTheUninterruptedRun) {
  struct Case {
    std::string name, scenario, sets;
    int every;
  };
  const std::string small =
      " --set sample.size_m=[0.03,0.03,0.06] --set sample.compacity=0.55 --quiet -j1";
  const std::vector<Case> cases = {
      {"oedometric", short_compression().string(), "", 500},
      {"triaxial", scenario_file("triaxial.toml").string(),
       " --set test.confining_pressure_MPa=20 --set test.max_axial_strain=0.003 --set "
       "test.strain_rate_per_s=50"
       " --set output.history_every=20",
       150},
      // 1/s instead of the shipped quasi-static 0.0625/s: the same code path in 16 times fewer
      // steps
      {"tension", scenario_file("uniaxial_tension.toml").string(),
       " --set output.history_every=20 --set test.strain_rate_per_s=1", 100},
  };
  for (const auto& c : cases) {
    const fs::path ref = fresh_dir("resume_ref_" + c.name),
                   ckpt = fresh_dir("resume_ckpt_" + c.name),
                   resumed = fresh_dir("resume_res_" + c.name);
    const auto started = std::chrono::steady_clock::now();
    auto r = run_satdem("run " + c.scenario + " --out " + ref.string() + small + c.sets);
    const double process_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    ASSERT_EQ(r.status, 0) << r.output;
    {  // timing.json's stage times, against clocks they do not come from
      const auto timing = read_json(ref / "timing.json");
      const auto& st = timing["stages_s"];
      // the steps the stage timers counted are the steps the run made (summary.json)
      EXPECT_EQ(st["steps"], read_json(ref / "summary.json")["steps"]) << c.name;
      double measured = 0;  // the four timed stages
      for (const char* k : {"neighbors", "forces", "integrate", "walls"}) {
        EXPECT_GE(st[k].get<double>(), 0.0) << c.name << " " << k;
        measured += st[k].get<double>();
      }
      // the stages run inside the loop, whose time the run measures with its own clock, and the
      // loop inside the process, timed here from outside
      const double loop = timing["loop_wall_time_s"].get<double>();
      EXPECT_GT(measured, 0.0) << c.name;
      EXPECT_LE(measured, loop) << c.name << ": stages timed outside the loop";
      EXPECT_LT(loop, process_s) << c.name << ": a loop longer than the process that ran it";
      // one thread (-j1): its CPU time over the loop cannot exceed the loop's wall time (10 ms
      // for the two clocks read one after the other), and the loop does work
      const double cpu = timing["loop_cpu_time_s"].get<double>();
      EXPECT_GT(cpu, 0.0) << c.name;
      EXPECT_LE(cpu, loop + 0.01) << c.name << ": CPU time from outside the loop";
      // the force stage does the work of every link and contact (tens of ns each) where the
      // integration does a few ns per sphere, with 6 links per sphere: forces above integrate by
      // a factor 5 or more on this sample, so any timer that swaps or drops a stage fails this
      EXPECT_GT(st["forces"].get<double>(), st["integrate"].get<double>()) << c.name;
    }
    r = run_satdem("run " + c.scenario + " --out " + ckpt.string() + small + c.sets +
                   " --checkpoint-every " + std::to_string(c.every));
    ASSERT_EQ(r.status, 0) << r.output;
    expect_same_outputs(ref, ckpt);  // checkpoints change nothing
    fs::create_directories(resumed);
    fs::copy_file(ckpt / "checkpoint.satdem-ckpt", resumed / "checkpoint.satdem-ckpt");
    r = run_satdem("resume " + resumed.string() + " --quiet -j1");
    ASSERT_EQ(r.status, 0) << c.name << ": " << r.output;
    expect_same_outputs(ref, resumed);
    if (c.name != "oedometric") {  // the shipped scenarios: the recommended model's pore water
      EXPECT_TRUE(fs::exists(ref / "pore_pressure.csv")) << c.name;
    }
    EXPECT_EQ(read_json(resumed / "timing.json")["segments"], 2);
  }
}

// Issue 6: the outputs of a run are byte-identical with 1 and 2 threads. The default sample, so
// that every loop of the step runs in parallel (more than kParallelMin entries), in uniaxial
// tension to failure: links break, contacts form, the neighbour list changes. Every file the run
// writes is compared, except timing.json (wall times).
TEST(Determinism, RunOutputsByteIdenticalWithOneAndTwoThreads) {
  const fs::path one = fresh_dir("threads_1"), two = fresh_dir("threads_2");
  // 1/s instead of the shipped quasi-static rate: the same breakage, in 16 times fewer steps
  const std::string args =
      " --quiet --set output.history_every=20 --set output.vtk_every=200 --set "
      "test.strain_rate_per_s=1";
  auto r = run_satdem("run " + scenario_file("uniaxial_tension.toml").string() + " --out " +
                      one.string() + args + " -j1");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_satdem("run " + scenario_file("uniaxial_tension.toml").string() + " --out " +
                 two.string() + args + " -j2");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto summary = read_json(one / "summary.json");
  ASSERT_GT(summary["spheres"].get<int>(), 3000);      // the default sample
  EXPECT_GT(summary["broken_links"].get<int>(), 100);  // breakage and its list updates ran
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(one)) {
    const std::string name = e.path().filename().string();
    if (name == "timing.json") continue;
    ASSERT_TRUE(fs::exists(two / name)) << name;
    EXPECT_TRUE(read_file(e.path()) == read_file(two / name))
        << name << " differs between 1 and 2 threads";
    ++files;
  }
  // history, summary, sample, two .pvd and the spheres and links at steps 0, 200, 400 and the end
  EXPECT_GE(files, 13u);
}

// A checkpoint in the hydrostatic phase of a triaxial test (servo off, before the switch), and
// one in the deviatoric phase, both resume to the same outputs.
TEST(Resume, FromEitherPhaseOfATriaxialTest) {
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  const Scenario s =
      load(scenario_file("triaxial.toml"),
           {"test.confining_pressure_MPa=20", "test.max_axial_strain=0.003",
            "test.strain_rate_per_s=50", "output.history_every=20", "output.vtk_links=false"});
  const fs::path ref = fresh_dir("phase_ref");
  RunOptions opt;
  opt.sample_cache_dir = sample::sample_cache_dir_from_environment();
  opt.quiet = true;
  opt.out_dir = ref;
  opt.checkpoint_every.steps = 10;
  // the run has about 255 steps, the deviatoric phase from about 110
  std::vector<std::pair<std::int64_t, fs::path>> copies = {{30, fresh_dir("phase_hydro")},
                                                           {180, fresh_dir("phase_dev")}};
  std::vector<std::string> phases;
  opt.after_step = [&](Simulation&, std::int64_t step) {
    // the checkpoint of step - 1 is on disk (written at the end of the previous step)
    for (auto& [at, dir] : copies)
      if (step == at + 1) {
        fs::create_directories(dir);
        fs::copy_file(ref / "checkpoint.satdem-ckpt", dir / "checkpoint.satdem-ckpt");
      }
  };
  run_scenario(s, opt);
  const std::string history = read_file(ref / "history.csv");
  EXPECT_NE(history.find(",hydrostatic,"), std::string::npos);
  EXPECT_NE(history.find(",deviatoric,"), std::string::npos);
  for (auto& [at, dir] : copies) {
    RunOptions r;
    r.sample_cache_dir = sample::sample_cache_dir_from_environment();
    r.quiet = true;
    resume_run(dir, r);
    EXPECT_EQ(read_file(dir / "history.csv"), history) << "from step " << at;
    EXPECT_EQ(read_file(dir / "summary.json"), read_file(ref / "summary.json"))
        << "from step " << at;
  }
}

TEST(Resume, CompletedRunReplaysItsTail) {
  const fs::path dir = fresh_dir("resume_completed");
  auto r = run_satdem("run " + short_compression().string() + " --out " + dir.string() +
                      " --quiet -j1 --checkpoint-every 1000");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string history = read_file(dir / "history.csv");
  r = run_satdem("resume " + dir.string() + " --quiet -j1");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_file(dir / "history.csv"), history);
  r = run_satdem("resume " + dir.string() + " --check");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("valid checkpoint at step 1000"), std::string::npos) << r.output;
}

TEST(Resume, MissingCheckpointIsAnInputError) {
  const fs::path dir = fresh_dir("resume_missing");
  fs::create_directories(dir);
  const auto r = run_satdem("resume " + dir.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("no checkpoint there"), std::string::npos) << r.output;
}

// A signal stops the run at the end of a step: checkpoint, history.csv, summary.json
// ("interrupted"), the message with the resume command, exit 128 + signal; the resumed run
// finishes with the outputs of an uninterrupted one.
TEST(Interrupt, SignalSavesACheckpointAndTheResumeMatches) {
  const std::vector<std::string> sets = {"--set", "test.max_axial_strain=0.004", "--quiet", "-j1"};
  const fs::path ref = fresh_dir("signal_ref");
  std::vector<std::string> args = {"run", short_compression().string(), "--out", ref.string()};
  args.insert(args.end(), sets.begin(), sets.end());
  std::string cmd;
  for (const auto& a : std::vector<std::string>(args.begin() + 1, args.end())) cmd += " " + a;
  auto r = run_satdem("run" + cmd);
  ASSERT_EQ(r.status, 0) << r.output;
  for (const int sig : {SIGINT, SIGTERM}) {
    const fs::path dir = fresh_dir("signal_" + std::to_string(sig));
    std::vector<std::string> a = {"run",        short_compression().string(), "--out",
                                  dir.string(), "--checkpoint-every",         "100000"};
    a.insert(a.end(), sets.begin(), sets.end());
    const fs::path log =
        fs::temp_directory_path() /
        ("satdem_signal_" + std::to_string(::getpid()) + "_" + std::to_string(sig) + ".log");
    const pid_t pid = spawn_satdem(a, log);
    ASSERT_GT(pid, 0);
    // the first checkpoint (step 0) is written as the loop starts; then let it run a little
    for (int k = 0; k < 600 && !fs::exists(dir / "checkpoint.satdem-ckpt"); ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ::kill(pid, sig);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const std::string out = read_file(log);
    ASSERT_TRUE(WIFEXITED(status)) << out;
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig) << out;
    EXPECT_NE(out.find("interrupted at step"), std::string::npos) << out;
    EXPECT_NE(out.find("resume with: satdem resume " + dir.string()), std::string::npos) << out;
    const auto summary = read_json(dir / "summary.json");
    EXPECT_EQ(summary["status"], "interrupted");
    EXPECT_EQ(summary["interrupted"]["signal"], sig == SIGINT ? "SIGINT" : "SIGTERM");
    const auto step = summary["interrupted"]["step"].get<std::int64_t>();
    EXPECT_GT(step, 0);
    r = run_satdem("resume " + dir.string() + " --check");
    EXPECT_NE(r.output.find("valid checkpoint at step " + std::to_string(step)), std::string::npos)
        << r.output;
    r = run_satdem("resume " + dir.string() + " --quiet -j1");
    ASSERT_EQ(r.status, 0) << r.output;
    expect_same_outputs(ref, dir);
  }
}

// `satdem resume --set` may move where a run stops: a run to 0.002 of axial strain, resumed from
// its last checkpoint with test.max_axial_strain=0.004, writes the history of a run made to
// 0.004 from the start, byte for byte (the state at the checkpoint is the same, the rest is the
// same deterministic computation with the new end). Physics keys are refused, naming the key.
TEST(Resume, SetMovesTheEndAndNothingElse) {
  const std::string common =
      " --quiet -j1 --set output.history_every=20 --set test.strain_rate_per_s=20";
  const fs::path longer = fresh_dir("resume_set_ref"), dir = fresh_dir("resume_set");
  auto r = run_satdem("run " + short_compression().string() + " --out " + longer.string() + common +
                      " --set test.max_axial_strain=0.004");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_satdem("run " + short_compression().string() + " --out " + dir.string() + common +
                 " --set test.max_axial_strain=0.002 --checkpoint-every 100");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string shorter = read_file(dir / "history.csv");
  ASSERT_LT(shorter.size(), read_file(longer / "history.csv").size());
  r = run_satdem("resume " + dir.string() + " --quiet -j1 --set test.max_axial_strain=0.004");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(read_file(dir / "history.csv") == read_file(longer / "history.csv"));
  const auto summary = read_json(dir / "summary.json");
  EXPECT_EQ(summary["resumed_with"][0], "test.max_axial_strain=0.004");
  EXPECT_EQ(summary["final_axial_strain"],
            read_json(longer / "summary.json")["final_axial_strain"]);

  r = run_satdem("resume " + dir.string() + " --quiet --set material.saturation=1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--set material.saturation=1: a resumed run can change only"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("test.max_axial_strain"), std::string::npos) << r.output;
}
