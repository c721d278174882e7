// Runs a fuzz target on files instead of generated inputs: each argument is a file or a folder
// of files (the seed corpus, tests/fuzz/regressions). A file that crashes the reader or makes it
// throw anything but a user error ends the run with a failure naming the file.
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path p(argv[i]);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::recursive_directory_iterator(p)) {
        if (e.is_regular_file()) files.push_back(e.path());
      }
    } else {
      files.push_back(p);
    }
  }
  int ran = 0;
  for (const auto& file : files) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes(std::istreambuf_iterator<char>(in), {});
    try {
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: the reader threw %s\n", file.c_str(), e.what());
      return 1;
    }
    ++ran;
  }
  std::printf("%d file(s) read without a crash or an unexpected exception\n", ran);
  return ran > 0 ? 0 : 1;
}
