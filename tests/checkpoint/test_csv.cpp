// The CSV reader of io/csv.hpp against hand-written tables.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "io/csv.hpp"

using namespace satdem;

TEST(Csv, ColumnsByNameTextAndNumbers) {
  const io::CsvTable t =
      io::parse_csv("step,phase,stress_MPa\n0,hydrostatic,1.5\r\n10,deviatoric,-2e3\n\n");
  ASSERT_EQ(t.header.size(), 3u);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.text("phase"), (std::vector<std::string>{"hydrostatic", "deviatoric"}));
  EXPECT_EQ(t.column("stress_MPa"), (std::vector<double>{1.5, -2000.0}));
  EXPECT_EQ(t.column("step"), (std::vector<double>{0.0, 10.0}));
  EXPECT_TRUE(t.column("absent").empty());
  EXPECT_EQ(t.index("absent"), t.header.size());
}

TEST(Csv, ShortRowsAreSkippedAndBadNumbersNamed) {
  // a history cut by a crash ends in a short row; it is dropped, not read as zeros
  const io::CsvTable t = io::parse_csv("a,b\n1,2\n3");
  EXPECT_EQ(t.column("a"), (std::vector<double>{1.0}));
  const io::CsvTable bad = io::parse_csv("a,b\n1,x2\n");
  try {
    (void)bad.column("b");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("row 2, column 'b': 'x2'"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)io::read_csv("/nonexistent/history.csv"), InputError);
}
