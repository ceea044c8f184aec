// Checkpoint files (restart module): records come back as written, and a
// damaged, truncated or foreign checkpoint is refused with one clear line.
#include <peridsif/base/exceptions.h>
#include <peridsif/restart/checkpoint.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

using namespace peridsif;

namespace
{
  const std::string work = std::filesystem::temp_directory_path() / "peridsif_test_restart";

  std::string write_example(const std::string &name)
  {
    std::filesystem::create_directories(work);
    restart::Writer w("pd");
    w.put("count", std::uint64_t(42));
    w.put("values", std::vector<double>{1.5, -0., std::numeric_limits<double>::denorm_min(), 1e300});
    w.put("flags", std::vector<std::uint8_t>{0, 1, 255});
    w.put("ids", std::vector<std::uint64_t>{7, 1ull << 60});
    w.put("note", std::string("a\0b", 3));
    w.put("time", 2.5e-6);
    const std::string file = work + "/" + name;
    w.commit(file);
    return file;
  }

  template <typename F>
  std::string error_of(F &&f)
  {
    try
      {
        f();
      }
    catch (const Error &e)
      {
        return e.what();
      }
    return "";
  }
} // namespace

TEST(Checkpoint, RecordsComeBackBitForBit)
{
  const std::string file = write_example("good.bin");
  EXPECT_FALSE(std::filesystem::exists(file + ".tmp")); // renamed, not left behind
  restart::Reader r(file, "pd");
  EXPECT_EQ(r.get_integer("count"), 42u);
  const auto v = r.get_doubles("values");
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0], 1.5);
  EXPECT_TRUE(std::signbit(v[1]));
  EXPECT_EQ(v[2], std::numeric_limits<double>::denorm_min());
  EXPECT_EQ(v[3], 1e300);
  EXPECT_EQ(r.get_bytes("flags"), (std::vector<std::uint8_t>{0, 1, 255}));
  EXPECT_EQ(r.get_integers("ids"), (std::vector<std::uint64_t>{7, 1ull << 60}));
  EXPECT_EQ(r.get_text("note"), std::string("a\0b", 3));
  EXPECT_EQ(r.get_double("time"), 2.5e-6);
}

TEST(Checkpoint, WrongRecordKindOrRunIsRefused)
{
  const std::string file = write_example("order.bin");
  {
    restart::Reader r(file, "pd");
    EXPECT_NE(error_of([&] { r.get_integer("other"); }).find("'count' where 'other' was expected"),
              std::string::npos);
  }
  {
    restart::Reader r(file, "pd");
    EXPECT_NE(error_of([&] { r.expect("count", 41, "the number of particles"); })
                .find("belongs to another run: the number of particles differs (42 there, 41 here)"),
              std::string::npos);
  }
  {
    restart::Reader r(file, "pd");
    EXPECT_NE(error_of([&] { r.get_doubles("count"); }).find("holds integers, not doubles"),
              std::string::npos);
  }
  EXPECT_NE(error_of([&] { restart::Reader(file, "fem"); }).find("of a 'pd' run, not of a 'fem' run"),
            std::string::npos);
  EXPECT_NE(error_of([&] { restart::Reader(work + "/missing.bin", "pd"); }).find("cannot open"),
            std::string::npos);
}

TEST(Checkpoint, DamagedOrTruncatedFileIsRefused)
{
  const std::string file = write_example("damaged.bin");
  const auto        size = std::filesystem::file_size(file);
  std::string       bytes(size, '\0');
  std::ifstream(file, std::ios::binary).read(bytes.data(), size);
  // every single flipped byte and every truncation is caught (hash, magic)
  std::size_t n_refused = 0, n_tried = 0;
  for (std::size_t k = 0; k < size; k += 7)
    {
      std::string copy = bytes;
      copy[k] ^= 0x20;
      std::ofstream(work + "/flipped.bin", std::ios::binary) << copy;
      ++n_tried;
      n_refused += !error_of([&] { restart::Reader(work + "/flipped.bin", "pd"); }).empty();
      std::ofstream(work + "/cut.bin", std::ios::binary) << bytes.substr(0, k);
      ++n_tried;
      n_refused += !error_of([&] { restart::Reader(work + "/cut.bin", "pd"); }).empty();
    }
  EXPECT_EQ(n_refused, n_tried);
  std::ofstream(work + "/text.bin") << "not a checkpoint at all, but long enough to hold a hash";
  EXPECT_NE(error_of([&] { restart::Reader(work + "/text.bin", "pd"); }).find("is not a PeriDSIF checkpoint"),
            std::string::npos);
}

TEST(Checkpoint, HashSeesEveryBit)
{
  std::vector<double> a(1000, 1.);
  const auto          h = restart::Hash().add(a).value();
  a[500]                = std::nextafter(1., 2.);
  EXPECT_NE(restart::Hash().add(a).value(), h);
  a.pop_back();
  a[500] = 1.;
  EXPECT_NE(restart::Hash().add(a).value(), h); // the length counts
  EXPECT_NE(restart::Hash().add(std::string("ab")).add(std::string("c")).value(),
            restart::Hash().add(std::string("a")).add(std::string("bc")).value());
}
