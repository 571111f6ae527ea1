#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "common/files.h"
#include "pipeline/calib/pair_table.h"

namespace pv {
namespace {

const std::vector<std::string> kRigid{"cam_x", "cam_y", "cam_z", "robot_x", "robot_y", "robot_z"};

}  // namespace

TEST(PairTable, ReadsCsvWithCommentsReorderedAndExtraColumns) {
  const std::string text =
      "# measured 2026-12-01 with the pointer tool\n"
      "id, robot_x, robot_y, robot_z, cam_x, cam_y, cam_z\n"
      "\n"
      "p1, 1, 2, 3, 4, 5, 6   # first\n"
      "p2; -1.5; 2e2; +3; 4; 5; 6\n";
  auto t = parsePairTable(text, "csv", "pairs.csv", kRigid, {});
  ASSERT_TRUE(t) << t.error().message;
  ASSERT_EQ(t->rows.size(), 2u);
  EXPECT_EQ(t->rows[0], (std::vector<double>{4, 5, 6, 1, 2, 3}));
  EXPECT_EQ(t->rows[1], (std::vector<double>{4, 5, 6, -1.5, 200, 3}));
  EXPECT_EQ(t->lines, (std::vector<int>{4, 5}));
  EXPECT_EQ(t->where(1), "pairs.csv:5");
}

TEST(PairTable, WhitespaceSeparatedAndOptionalColumns) {
  auto t = parsePairTable("u v x y theta\n1 2 3 4 5\n6 7 8 9 10\n", "csv", "p.txt", {"u", "v", "x", "y"}, {"theta"});
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_EQ(t->column("theta"), 4);
  EXPECT_EQ(t->rows[1][4], 10);
  t = parsePairTable("u,v,x,y\n1,2,3,4\n", "csv", "p.csv", {"u", "v", "x", "y"}, {"theta"});
  ASSERT_TRUE(t);
  EXPECT_EQ(t->column("theta"), -1);
}

TEST(PairTable, ErrorsNameTheFileAndLine) {
  auto t = parsePairTable("cam_x,cam_y,cam_z,robot_x,robot_y\n", "csv", "a.csv", kRigid, {});
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().code, Errc::kParse);
  EXPECT_NE(t.error().message.find("a.csv:1: missing column(s) robot_z"), std::string::npos) << t.error().message;

  const std::string header = "cam_x,cam_y,cam_z,robot_x,robot_y,robot_z\n";
  t = parsePairTable(header + "1,2,3,4,5,6\n1,2,3,4,5\n", "csv", "a.csv", kRigid, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("a.csv:3:"), std::string::npos) << t.error().message;

  t = parsePairTable(header + "# c\n1,2,x3,4,5,6\n", "csv", "a.csv", kRigid, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("a.csv:3: 'x3' in column cam_z is not a number"), std::string::npos)
      << t.error().message;

  t = parsePairTable(header + "1,2,3,nan,5,6\n", "csv", "a.csv", kRigid, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("a.csv:2"), std::string::npos) << t.error().message;

  t = parsePairTable(header + "1,2,,4,5,6\n", "csv", "a.csv", kRigid, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("a.csv:2"), std::string::npos) << t.error().message;

  EXPECT_FALSE(parsePairTable(header, "csv", "a.csv", kRigid, {}));
  EXPECT_FALSE(parsePairTable("", "csv", "a.csv", kRigid, {}));
}

TEST(PairTable, ReadsJsonListsAndRefusesBadOnes) {
  const std::string text =
      R"({"pairs": [{"u": 1, "v": 2, "x": 3, "y": 4}, {"U": 5, "v": 6, "x": 7, "y": 8.5, "note": "ok"}]})";
  auto t = parsePairTable(text, "json", "p.json", {"u", "v", "x", "y"}, {"theta"});
  ASSERT_TRUE(t) << t.error().message;
  ASSERT_EQ(t->rows.size(), 2u);
  EXPECT_EQ(t->rows[1], (std::vector<double>{5, 6, 7, 8.5}));

  t = parsePairTable(R"([{"u": 1, "v": 2, "x": 3, "y": 4}, {"u": 1, "v": "2", "x": 3, "y": 4}])", "json", "p.json",
                     {"u", "v", "x", "y"}, {});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("pair 2: v is not a number"), std::string::npos) << t.error().message;
  EXPECT_FALSE(parsePairTable("[{\"u\": 1", "json", "p.json", {"u"}, {}));
  EXPECT_FALSE(parsePairTable("{}", "json", "p.json", {"u"}, {}));
}

TEST(PairTable, ReadsFilesByContent) {
  const auto p = std::filesystem::temp_directory_path() / ("pv_pairs_" + std::to_string(::getpid()) + ".txt");
  ASSERT_TRUE(writeFileAtomic(p, "[{\"u\": 1, \"v\": 2, \"x\": 3, \"y\": 4}]"));
  auto t = readPairTable(p, {"u", "v", "x", "y"}, {});
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_EQ(t->rows.size(), 1u);
  std::filesystem::remove(p);
  t = readPairTable(p, {"u"}, {});
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().code, Errc::kNotFound);
}

}  // namespace pv
