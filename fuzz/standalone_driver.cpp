// A driver for the fuzz targets when libFuzzer is not at hand (GCC builds, and CTest): replays
// every file of the seed corpus directories, then runs a bounded number of mutations of them
// (bit flips, byte changes, insertions and deletions, block duplication, splices of two
// inputs, and tokens that parsers find hard), reproducibly from a seed. It is not coverage
// guided; `./scripts/dev fuzz` runs the same targets under clang's libFuzzer for that.
//
//   NAME_fuzz [--runs N] [--seed S] [--max-seconds T] [--max-len L] DIR_OR_FILE...
//
// On a failed property the target aborts; the driver first writes the input it was running
// to ./crash-NAME-<run> (so a finding can be replayed by passing that file) and names it.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

std::vector<std::uint8_t> g_current;
std::string g_crash_path;

extern "C" void on_abort(int) {
  if (std::FILE* f = std::fopen(g_crash_path.c_str(), "wb")) {
    std::fwrite(g_current.data(), 1, g_current.size(), f);
    std::fclose(f);
    std::fprintf(stderr, "the input is in %s\n", g_crash_path.c_str());
  }
  std::signal(SIGABRT, SIG_DFL);
  std::abort();
}

std::vector<std::uint8_t> read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

const char* const kTokens[] = {"nan",
                               "NaN",
                               "inf",
                               "-inf",
                               "1e999",
                               "-0",
                               "1e-320",
                               "0x10",
                               ",",
                               "\n",
                               "\r\n",
                               "\"",
                               "{",
                               "}",
                               "[",
                               "]",
                               ":",
                               "null",
                               "true",
                               "-",
                               "time",
                               "eta.WG1",
                               "9999999999999999999",
                               ""};

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  std::size_t below(std::size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }

  std::vector<std::uint8_t> mutate(std::vector<std::uint8_t> x,
                                   const std::vector<std::uint8_t>& other, std::size_t max_len) {
    const std::size_t count = 1 + below(4);
    for (std::size_t k = 0; k < count; ++k) {
      switch (below(7)) {
        case 0:  // flip a bit
          if (!x.empty()) x[below(x.size())] ^= static_cast<std::uint8_t>(1u << below(8));
          break;
        case 1:  // replace a byte
          if (!x.empty()) x[below(x.size())] = static_cast<std::uint8_t>(below(256));
          break;
        case 2:  // insert a byte
          x.insert(x.begin() + static_cast<std::ptrdiff_t>(below(x.size() + 1)),
                   static_cast<std::uint8_t>(below(256)));
          break;
        case 3: {  // delete a range
          if (x.empty()) break;
          const std::size_t at = below(x.size()),
                            len = 1 + below(std::min<std::size_t>(16, x.size() - at));
          x.erase(x.begin() + static_cast<std::ptrdiff_t>(at),
                  x.begin() + static_cast<std::ptrdiff_t>(at + len));
          break;
        }
        case 4: {  // duplicate a block
          if (x.empty()) break;
          const std::size_t at = below(x.size()),
                            len = 1 + below(std::min<std::size_t>(64, x.size() - at));
          const std::vector<std::uint8_t> block(x.begin() + static_cast<std::ptrdiff_t>(at),
                                                x.begin() + static_cast<std::ptrdiff_t>(at + len));
          x.insert(x.begin() + static_cast<std::ptrdiff_t>(below(x.size() + 1)), block.begin(),
                   block.end());
          break;
        }
        case 5: {  // splice with another input
          if (other.empty()) break;
          const std::size_t cut = below(x.size() + 1), from = below(other.size());
          x.resize(cut);
          x.insert(x.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
          break;
        }
        default: {  // a hard token, replacing a short run or inserted
          const std::string token = kTokens[below(std::size(kTokens))];
          const std::size_t at = below(x.size() + 1);
          const std::size_t len = std::min<std::size_t>(below(4), x.size() - at);
          x.erase(x.begin() + static_cast<std::ptrdiff_t>(at),
                  x.begin() + static_cast<std::ptrdiff_t>(at + len));
          x.insert(x.begin() + static_cast<std::ptrdiff_t>(at), token.begin(), token.end());
          break;
        }
      }
    }
    if (x.size() > max_len) x.resize(max_len);
    return x;
  }

 private:
  std::mt19937_64 rng_;
};

}  // namespace

int main(int argc, char** argv) {
  std::size_t runs = 10000, max_len = 1 << 16;
  std::uint64_t seed = 1;
  double max_seconds = 60.0;
  std::vector<std::filesystem::path> inputs;
  const std::string name = std::filesystem::path(argv[0]).filename().string();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* flag) -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s: %s needs a value\n", name.c_str(), flag);
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--runs")
        runs = std::stoul(value("--runs"));
      else if (a == "--seed")
        seed = std::stoull(value("--seed"));
      else if (a == "--max-seconds")
        max_seconds = std::stod(value("--max-seconds"));
      else if (a == "--max-len")
        max_len = std::stoul(value("--max-len"));
      else
        inputs.emplace_back(a);
    } catch (const std::exception&) {
      std::fprintf(stderr, "%s: %s = '%s' is not a number\n", name.c_str(), a.c_str(), argv[i]);
      return 2;
    }
  }
  std::vector<std::vector<std::uint8_t>> corpus;
  for (const auto& p : inputs) {
    if (std::filesystem::is_directory(p)) {
      std::vector<std::filesystem::path> files;
      for (const auto& e : std::filesystem::directory_iterator(p)) {
        if (e.is_regular_file()) files.push_back(e.path());
      }
      std::sort(files.begin(), files.end());  // a reproducible order
      for (const auto& f : files) corpus.push_back(read_file(f));
    } else if (std::filesystem::is_regular_file(p)) {
      corpus.push_back(read_file(p));
    } else {
      std::fprintf(stderr, "%s: %s is neither a file nor a directory\n", name.c_str(), p.c_str());
      return 2;
    }
  }
  if (corpus.empty()) corpus.emplace_back();
  std::signal(SIGABRT, on_abort);

  const std::size_t seeds = corpus.size();
  const auto started = std::chrono::steady_clock::now();
  std::size_t done = 0;
  auto run_one = [&](std::vector<std::uint8_t> input) {
    g_current = std::move(input);
    g_crash_path = "crash-" + name + "-" + std::to_string(done);
    LLVMFuzzerTestOneInput(g_current.data(), g_current.size());
    ++done;
  };
  for (const auto& c : corpus) run_one(c);
  Mutator mutator(seed);
  for (std::size_t r = 0; r < runs; ++r) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() >
        max_seconds)
      break;
    const auto& base = corpus[mutator.below(corpus.size())];
    const auto& other = corpus[mutator.below(corpus.size())];
    auto input = mutator.mutate(base, other, max_len);
    // Keep some mutants as new bases, so that mutations accumulate (bounded pool).
    if (mutator.below(8) == 0 && corpus.size() < 4096) corpus.push_back(input);
    run_one(std::move(input));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::printf("%s: %zu inputs (%zu seeds) in %.1f s, seed %llu: no property violated\n",
              name.c_str(), done, seeds, seconds, static_cast<unsigned long long>(seed));
  return 0;
}
