// History::parse_csv / read_csv: a history.csv read back through history_columns(), the one
// reader of the files satdem writes (the campaign, the calibration and the tests use it).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/error.hpp"
#include "run/history.hpp"

using namespace satdem;

namespace {

/// A history of three rows whose every column differs from row to row.
History three_rows() {
  History h;
  const std::string phases[] = {"hydrostatic", "hydrostatic", "deviatoric"};
  for (int k = 0; k < 3; ++k) {
    Measures m;
    m.strain = {1e-4 * k, -2e-4 * k, 3.141592653589793e-3 * k};
    m.stress = {1e6 * k, 2e6 * k, 1.2345678912345e8 * k};
    m.axial_strain = m.strain[2];
    m.deviatoric_axial_strain = 0.5 * m.strain[2];
    m.volumetric_strain = m.strain[0] + m.strain[1] + m.strain[2];
    m.mean_stress = (m.stress[0] + m.stress[1] + m.stress[2]) / 3;
    m.deviatoric_stress = m.stress[2] - 0.5 * (m.stress[0] + m.stress[1]);
    Observation o;
    o.stress(0, 0) = -1.5e6 * k;
    o.stress(1, 1) = -2.5e6 * k;
    o.stress(2, 2) = -3.5e6 * k;
    o.kinetic_energy = 1.0 / 3.0 * k;
    o.unbalanced_force = 0.01 * k;
    o.intact_links = 1000 - k;
    o.broken_links = std::size_t(k);
    o.active_contacts = 7u * k;
    o.links_at_cap = 3u * k;
    h.append({100 * k, 1e-5 * k, &phases[k], &m, &o});
  }
  return h;
}

std::string error_of(const std::string& csv) {
  try {
    (void)History::parse_csv(csv, "runs/x/history.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(HistoryCsv, ReadsBackWhatTheWriterWrote) {
  const History h = three_rows();
  const History r = History::parse_csv(h.csv(), "history.csv");
  ASSERT_EQ(r.rows(), 3u);
  EXPECT_EQ(r.csv(), h.csv());  // the same text again, cell for cell
  EXPECT_EQ(r.texts("phase"), h.texts("phase"));
  EXPECT_EQ(r.numbers("step"), h.numbers("step"));
  EXPECT_EQ(r.numbers("intact_links"), h.numbers("intact_links"));
  // real columns come back to the digits written: 9 significant (6 for the energy), so a
  // relative 5e-9 (5e-6) is half a unit of the last digit
  const auto &a = h.numbers("stress_z_MPa"), &b = r.numbers("stress_z_MPa");
  for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(b[k], a[k], 5e-9 * std::abs(a[k])) << k;
  const auto &ea = h.numbers("kinetic_energy_J"), &eb = r.numbers("kinetic_energy_J");
  for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(eb[k], ea[k], 5e-6 * std::abs(ea[k])) << k;
  EXPECT_THROW((void)r.numbers("phase"), std::out_of_range);
  EXPECT_THROW((void)r.texts("step"), std::out_of_range);
}

TEST(HistoryCsv, ACutLastLineIsLeftOutAndCrlfOrBlankLinesAreRead) {
  const History h = three_rows();
  const std::string& csv = h.csv();
  // a run killed while writing: the last line lacks its end
  const std::string cut = csv.substr(0, csv.size() - 5);
  EXPECT_EQ(History::parse_csv(cut, "h").rows(), 2u);
  std::string crlf;
  for (const char c : csv) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  EXPECT_EQ(History::parse_csv(crlf + "\n", "h").csv(), csv);
}

TEST(HistoryCsv, ErrorsNameTheFileTheLineAndTheColumn) {
  const std::string csv = three_rows().csv();
  const std::size_t header_end = csv.find('\n');
  // another version's header
  EXPECT_NE(error_of("step,time_s,stage\n")
                .find("runs/x/history.csv: column 3 of the header is 'stage', this version writes "
                      "'phase'"),
            std::string::npos)
      << error_of("step,time_s,stage\n");
  EXPECT_NE(error_of("").find("runs/x/history.csv: no header line"), std::string::npos);
  // a cell that is not a number: line 3 is the second row, column 2 is time_s
  std::string bad = csv;
  const std::size_t row2 = bad.find('\n', header_end + 1) + 1;
  const std::size_t comma = bad.find(',', row2);
  bad.replace(comma + 1, bad.find(',', comma + 1) - comma - 1, "1e-5x");
  EXPECT_NE(error_of(bad).find("runs/x/history.csv: line 3, column 'time_s': '1e-5x' is not a "
                               "number"),
            std::string::npos)
      << error_of(bad);
  // an integer column that holds a fraction
  std::string frac = csv;
  frac.replace(row2, frac.find(',', row2) - row2, "100.5");
  EXPECT_NE(error_of(frac).find("line 3, column 'step': '100.5' is not an integer"),
            std::string::npos)
      << error_of(frac);
  // a row with a cell too few
  const std::string short_row = csv.substr(0, header_end + 1) + "0,0\n";
  EXPECT_NE(error_of(short_row).find("line 2 has 2 cells"), std::string::npos);
  EXPECT_THROW((void)History::read_csv("/nonexistent/history.csv"), InputError);
}
