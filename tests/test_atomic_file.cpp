// ratbody::write_file_atomically: the one way a file users keep is written. A finished write leaves exactly the
// file; every kind of failure leaves what stood there before (or nothing) and no temporary, with an error
// naming the path.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>

#include "ratbody/error.hpp"
#include "ratbody/geom/mesh.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/geom/primitives.hpp"
#include "ratbody/atomic_file.hpp"
#include "support/files.hpp"

using namespace ratbody;
namespace fs = std::filesystem;

namespace {

std::string fresh_dir(const std::string& name) {
  const std::string d = test::temp_path(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The names in `dir`, sorted: what a user would see there.
std::vector<std::string> listing(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(atomic_file, writes_the_file_and_nothing_else) {
  const std::string dir = fresh_dir("ok");
  const std::string p = dir + "/out.txt";
  ratbody::write_file_atomically(p, [](std::ostream& os) { os << "hello\n"; });
  EXPECT_EQ(test::read_file(p), "hello\n");
  EXPECT_EQ(listing(dir), std::vector<std::string>{"out.txt"});
  // Over an existing file: replaced whole.
  ratbody::write_file_atomically(p, [](std::ostream& os) { os << "second"; });
  EXPECT_EQ(test::read_file(p), "second");
  EXPECT_EQ(listing(dir), std::vector<std::string>{"out.txt"});
}

TEST(atomic_file, temporary_is_beside_the_file_and_keeps_its_extension) {
  const std::string t = ratbody::temporary_path("/a/b/frame.png");
  EXPECT_EQ(fs::path(t).parent_path(), fs::path("/a/b"));
  EXPECT_EQ(fs::path(t).extension(), ".png");  // OpenCV picks the format by it
  EXPECT_NE(t, "/a/b/frame.png");
  EXPECT_NE(fs::path(t).filename().string().find(".tmp"), std::string::npos);
}

TEST(atomic_file, a_body_that_throws_leaves_the_old_file_and_no_temporary) {
  const std::string dir = fresh_dir("throws");
  const std::string p = dir + "/keep.csv";
  ratbody::write_file_atomically(p, [](std::ostream& os) { os << "old\n"; });
  EXPECT_THROW(ratbody::write_file_atomically(p,
                                         [](std::ostream& os) {
                                           os << "half of the new";
                                           throw std::runtime_error("a value went bad");
                                         }),
               std::runtime_error);  // the body's own exception passes through
  EXPECT_EQ(test::read_file(p), "old\n");
  EXPECT_EQ(listing(dir), std::vector<std::string>{"keep.csv"});
}

TEST(atomic_file, a_stream_that_fails_is_an_error_naming_the_path) {
  const std::string dir = fresh_dir("badstream");
  const std::string p = dir + "/never.bin";
  const std::string msg = error_of([&] {
    ratbody::write_file_atomically(p, [](std::ostream& os) {
      os << "some bytes";
      os.setstate(std::ios::badbit);  // what a full disk does to the stream
    });
  });
  EXPECT_NE(msg.find("never.bin"), std::string::npos) << msg;
  EXPECT_NE(msg.find("write failed"), std::string::npos) << msg;
  EXPECT_TRUE(listing(dir).empty());
}

TEST(atomic_file, a_missing_folder_is_an_error_naming_the_path) {
  const std::string dir = fresh_dir("nofolder");
  const std::string p = dir + "/not/there/out.txt";
  const std::string msg = error_of([&] { ratbody::write_file_atomically(p, [](std::ostream& os) { os << "x"; }); });
  EXPECT_NE(msg.find(p), std::string::npos) << msg;
  EXPECT_TRUE(listing(dir).empty());
}

TEST(atomic_file, a_rename_that_fails_removes_the_temporary) {
  const std::string dir = fresh_dir("rename");
  const std::string p = dir + "/a_folder.txt";
  fs::create_directories(p + "/inside");  // a non-empty directory cannot be replaced by a file
  const std::string msg = error_of([&] { ratbody::write_file_atomically(p, [](std::ostream& os) { os << "x"; }); });
  EXPECT_NE(msg.find("cannot rename"), std::string::npos) << msg;
  EXPECT_EQ(listing(dir), std::vector<std::string>{"a_folder.txt"});
  EXPECT_TRUE(fs::is_directory(p + "/inside"));
}

TEST(atomic_file, via_a_file_name_commits_what_the_writer_made) {
  const std::string dir = fresh_dir("via");
  const std::string p = dir + "/frame.png";
  ratbody::write_file_atomically_via(p, [&](const std::string& tmp) {
    EXPECT_EQ(fs::path(tmp).extension(), ".png");
    std::ofstream(tmp, std::ios::binary) << "png bytes";
    return true;
  });
  EXPECT_EQ(test::read_file(p), "png bytes");
  EXPECT_EQ(listing(dir), std::vector<std::string>{"frame.png"});

  // A writer that says it failed, after leaving half a file: error, old file kept, temporary gone.
  std::string msg = error_of([&] {
    ratbody::write_file_atomically_via(p, [](const std::string& tmp) {
      std::ofstream(tmp, std::ios::binary) << "half";
      return false;
    });
  });
  EXPECT_NE(msg.find("frame.png"), std::string::npos) << msg;
  EXPECT_EQ(test::read_file(p), "png bytes");
  EXPECT_EQ(listing(dir), std::vector<std::string>{"frame.png"});

  // A writer that says it succeeded but made nothing.
  msg = error_of([&] { ratbody::write_file_atomically_via(dir + "/ghost.exr", [](const std::string&) { return true; }); });
  EXPECT_NE(msg.find("ghost.exr"), std::string::npos) << msg;
  EXPECT_EQ(listing(dir), std::vector<std::string>{"frame.png"});
}

TEST(atomic_file, the_library_writers_use_it) {
  // A mesh writer onto a path it cannot take: the error names the path and no temporary is left beside it.
  const std::string dir = fresh_dir("writers");
  const std::string p = dir + "/mesh.ply";
  fs::create_directories(p + "/inside");
  const geom::Mesh m = geom::icosphere(1, 1.0);
  const std::string msg = error_of([&] { geom::write_mesh(p, m); });
  EXPECT_NE(msg.find("mesh.ply"), std::string::npos) << msg;
  EXPECT_EQ(listing(dir), std::vector<std::string>{"mesh.ply"});
}

// A killed run's temporaries (its pid gone) are removed; a live process's, the file itself and names that only look
// alike stay.
TEST(atomic_file, stale_temporaries_of_dead_processes_are_removed) {
  const std::string dir = fresh_dir("stale");
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  const std::string p = dir + "/model.safetensors";
  for (const std::string& name : {std::string("model.safetensors"), "model.safetensors.tmp-" + std::to_string(dead) + ".safetensors",
                                  "model.safetensors.tmp-" + std::to_string(getpid()) + ".safetensors",
                                  "model.safetensors.tmp-" + std::to_string(dead) + ".ply", std::string("model.safetensors.tmp-x.safetensors"),
                                  "other.safetensors.tmp-" + std::to_string(dead) + ".safetensors"})
    std::ofstream(dir + "/" + name) << "x";
  EXPECT_FALSE(process_is_gone(getpid()));
  EXPECT_TRUE(process_is_gone(dead));
  EXPECT_EQ(remove_stale_temporaries(p), 1);
  std::vector<std::string> want = {"model.safetensors", "model.safetensors.tmp-" + std::to_string(dead) + ".ply",
                                   "model.safetensors.tmp-" + std::to_string(getpid()) + ".safetensors",
                                   "model.safetensors.tmp-x.safetensors",
                                   "other.safetensors.tmp-" + std::to_string(dead) + ".safetensors"};
  std::sort(want.begin(), want.end());
  EXPECT_EQ(listing(dir), want);
  EXPECT_EQ(remove_stale_temporaries(dir + "/absent/model.safetensors"), 0);  // a folder that is not there: nothing
}
