// Issue 46: the cell grammar (numbers as spreadsheets write them, gaps, time stamps), the layout
// finder and the byte-level encoding choice, each against values written out by hand.
#include "io/grid.hpp"

#include <gtest/gtest.h>

#include "common/error.hpp"
#include "io/sheet_files.hpp"
#include "test_util.hpp"
#include "io/timestamp.hpp"
#include "io/units.hpp"

namespace uicfit::io {
namespace {

TEST(Numbers, ThousandsSeparatorsInEveryConvention) {
  EXPECT_EQ(parse_number("11.062,2", NumberFormat{',', '.'}), 11062.2);
  EXPECT_EQ(parse_number("-1.234.567,5", NumberFormat{',', '.'}), -1234567.5);
  EXPECT_EQ(parse_number("11,062.2", NumberFormat{'.', ','}), 11062.2);
  EXPECT_EQ(parse_number("11'062.25", NumberFormat{'.', '\''}), 11062.25);
  EXPECT_EQ(parse_number("11 062,2", NumberFormat{',', ' '}), 11062.2);
  EXPECT_EQ(parse_number("11\xC2\xA0" "062,2", NumberFormat{',', ' '}), 11062.2);  // no-break space
  EXPECT_EQ(parse_number("11\xE2\x80\xAF" "062,2", NumberFormat{',', ' '}), 11062.2);  // narrow no-break space
  EXPECT_EQ(parse_number("850,5", NumberFormat{',', '.'}), 850.5);   // below a thousand: no mark
  EXPECT_EQ(parse_number("11062,2", NumberFormat{',', '.'}), 11062.2);  // an ungrouped number is a number
  // Grouping that is not in threes is no number (it is a decimal mark in another convention).
  EXPECT_FALSE(parse_number("1.23,4", NumberFormat{',', '.'}));
  EXPECT_FALSE(parse_number("1234.567,8", NumberFormat{',', '.'}));
  EXPECT_FALSE(parse_number("1.2345", NumberFormat{',', '.'}));
  EXPECT_FALSE(parse_number("1.000,5", NumberFormat{',', 0}));  // no thousands mark declared
}

TEST(Numbers, SignsExponentsAndTheDecimalComma) {
  EXPECT_EQ(parse_number("+7", NumberFormat{}), 7.0);
  EXPECT_EQ(parse_number("1,2E-03", NumberFormat{',', 0}), 1.2e-3);
  EXPECT_EQ(parse_number("+4,7717000000E+01", NumberFormat{',', 0}), 47.717);
  EXPECT_EQ(parse_number(".5", NumberFormat{}), 0.5);
  EXPECT_EQ(parse_number("5.", NumberFormat{}), 5.0);
  for (const char* bad : {"", "+", "-", ".", "1e", "1e+", "1..2", "1.2.3", "0x10", "1,2", "12a", "--1", "1 2"})
    EXPECT_FALSE(parse_number(bad, NumberFormat{})) << bad;
}

TEST(Gaps, MarkersOfEmptyCellsAndOverloads) {
  for (const char* g : {"", " ", "NaN", "nan", "-", "n/a", "N/A", "#N/A", "OVL", "-OVL", "Overload", "overrange", "####", "Inf", "-inf", "1.#INF"})
    EXPECT_TRUE(is_gap_marker(g)) << g;
  for (const char* v : {"0", "-0.5", "x", "Weg", "1e5", "OVL2"}) EXPECT_FALSE(is_gap_marker(v)) << v;
  EXPECT_EQ(classify(Cell{"NaN", std::nullopt, false}, NumberFormat{}), CellClass::gap);
  EXPECT_EQ(classify(Cell{"", 3.0, false}, NumberFormat{}), CellClass::number);  // a native number
  EXPECT_EQ(classify(Cell{"09:41:17.250", std::nullopt, false}, NumberFormat{}), CellClass::stamp);
}

TEST(Stamps, IsoClockAndGermanDates) {
  const auto a = parse_stamp("2026-11-03 09:41:17.250"), b = parse_stamp("2026-11-03T09:41:17.250Z"), c = parse_stamp("03.11.2026 09:41:17,250");
  ASSERT_TRUE(a && b && c);
  EXPECT_TRUE(a->dated);
  EXPECT_EQ(a->day, b->day);
  EXPECT_EQ(a->day, c->day);
  EXPECT_DOUBLE_EQ(a->tod, 9 * 3600 + 41 * 60 + 17.25);
  EXPECT_EQ(a->day, 20760);  // date -d 2026-11-03 +%s, over 86400
  const auto off = parse_stamp("2026-11-03T10:41:17.250+01:00");
  ASSERT_TRUE(off);
  EXPECT_DOUBLE_EQ(off->tod, a->tod);  // the offset brought to UTC
  const auto clock = parse_stamp("23:59:59.995");
  ASSERT_TRUE(clock);
  EXPECT_FALSE(clock->dated);
  for (const char* bad : {"12.5", "25:00:00", "12:61:00", "2026-13-01 00:00:00", "2026-02-30 00:00:00", "12:00", "12:00:00.", "2026-11-03",
                          "12:00:00+01:00", "1e5"})
    EXPECT_FALSE(parse_stamp(bad)) << bad;
}

TEST(Stamps, SecondsFromTheFirstAcrossMidnight) {
  std::vector<Stamp> s;
  for (const char* t : {"23:59:59.990", "23:59:59.995", "00:00:00.000", "00:00:00.005"}) s.push_back(*parse_stamp(t));
  std::vector<size_t> rolls;
  const auto t = seconds_from_first(s, &rolls);
  ASSERT_EQ(rolls, std::vector<size_t>{2});
  EXPECT_NEAR(t[1], 0.005, 1e-9);
  EXPECT_NEAR(t[2], 0.010, 1e-9);
  EXPECT_NEAR(t[3], 0.015, 1e-9);
  // A dated clock that goes backwards is left as it is (the reader refuses it with its line).
  const auto d = seconds_from_first(std::vector<Stamp>{*parse_stamp("2026-11-03 00:00:01"), *parse_stamp("2026-11-03 00:00:00")});
  EXPECT_LT(d[1], 0.0);
}

TextLines lines_of(const std::string& s) { return decode_text(s, "mem.csv", std::nullopt); }

TEST(Layout, FooterCommentsAndNoHeader) {
  std::string csv = "Versuch 3\nt;x;F\ns;mm;kN\n";
  for (int i = 0; i < 30; ++i) csv += std::to_string(i) + ",5;" + std::to_string(i * 2) + ",25;" + (i == 10 ? "" : "1,5") + "\n";
  csv.insert(csv.find("12,5;"), "# operator: bump\n");
  csv += "Ende der Daten\nMax;58,25;1,5\n";
  const SniffedText s = sniff_text(lines_of(csv), "mem.csv");
  EXPECT_EQ(s.format.delimiter, ';');
  EXPECT_EQ(s.format.decimal, ',');
  EXPECT_EQ(s.format.header_line, 2);
  EXPECT_TRUE(s.format.unit_row);
  EXPECT_EQ(s.format.footer_lines, 2);
  EXPECT_EQ(s.layout.data_rows, 30u);
  std::string bare;
  for (int i = 0; i < 30; ++i) bare += std::to_string(i * 0.005) + "\t" + std::to_string(i) + "\n";
  const SniffedText b = sniff_text(lines_of("# sample rate: 200 Hz\n" + bare), "mem.csv");
  EXPECT_EQ(b.format.header_line, 0);
  EXPECT_EQ(b.format.data_line, 2);
  ASSERT_EQ(b.layout.header.size(), 2u);
  EXPECT_EQ(b.layout.header[1].name, "2");
  const auto rate = rate_in_preamble(b.layout.preamble);
  ASSERT_TRUE(rate);
  EXPECT_DOUBLE_EQ(rate->dt, 1.0 / 200.0);
}

TEST(Layout, RatesAndIntervalsInPreambles) {
  auto dt = [](const std::string& l) { return rate_in_preamble({l}).value_or(StatedRate{}).dt; };
  EXPECT_DOUBLE_EQ(dt("Abtastrate;500 Hz"), 1.0 / 500);
  EXPECT_DOUBLE_EQ(dt("Sample rate: 2 kHz"), 1.0 / 2000);
  EXPECT_DOUBLE_EQ(dt("dt = 0.002 s"), 0.002);
  EXPECT_DOUBLE_EQ(dt("Sampling interval\t2 ms"), 0.002);
  EXPECT_DOUBLE_EQ(dt("% Fs = 1024"), 1.0 / 1024);
  EXPECT_EQ(dt("Offset: 0.5 mm"), 0.0);
  EXPECT_EQ(dt("width = 3"), 0.0);
}

TEST(Layout, TwoReadingsOfTheNumbersAreRefused) {
  std::string csv = "t;x\n";
  for (int i = 1; i < 40; ++i) csv += std::to_string(i) + ".250;" + std::to_string(i % 7 + 1) + ".125\n";
  try {
    sniff_text(lines_of(csv), "mem.csv");
    ADD_FAILURE() << "two readings taken silently";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the numbers read two ways"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--thousands"), std::string::npos) << e.what();
  }
  EXPECT_EQ(sniff_text(lines_of(csv), "mem.csv", NumberFormat{'.', 0}).format.thousands, 0);
}

TEST(Encoding, Windows1250ToldFromLatin1ByTheBytes) {
  // "siła" in cp1250 is s i 0xB3 a; Latin-1 would read 0xB3 as a superscript three.
  const TextLines pl = lines_of("czas;przemieszczenie;si\xb3" "a\n");
  EXPECT_EQ(pl.encoding, Encoding::cp1250);
  EXPECT_EQ(pl.lines[0], "czas;przemieszczenie;si\xc5\x82" "a");
  // German umlauts are the same bytes in both: Latin-1, as before.
  const TextLines de = lines_of("Zeit;Weg;Kr\xe4" "fte\n");
  EXPECT_EQ(de.encoding, Encoding::latin1);
  EXPECT_EQ(de.lines[0], "Zeit;Weg;Kr\xc3\xa4" "fte");
  // Czech "čas" (0xE8) is "ès" in Latin-1, also letters: the bytes do not tell; a declaration does.
  EXPECT_EQ(lines_of("\xe8" "as;posun\n").encoding, Encoding::latin1);
  EXPECT_EQ(decode_text("\xe8" "as;posun\n", "mem.csv", Encoding::cp1250).lines[0], "\xc4\x8d" "as;posun");
}

TEST(Channels, NamesInSevenLanguagesAndBehindQualifiers) {
  for (const char* t : {"czas", "\xc4\x8d" "as", "temps", "tempo", "tid", "rig time", "Zeitstempel"}) EXPECT_EQ(channel_quantity(t), Quantity::time) << t;
  for (const char* x : {"przemieszczenie", "posun", "d\xc3\xa9placement", "spostamento", "f\xc3\xb6rskjutning", "LVDT 1", "Weg Aktor"})
    EXPECT_EQ(channel_quantity(x), Quantity::length) << x;
  for (const char* f : {"si\xc5\x82" "a", "s\xc3\xad" "la", "effort", "forza", "kraft", "friction force", "Kraft Aktor"})
    EXPECT_EQ(channel_quantity(f), Quantity::force) << f;
  for (const char* n : {"velocity", "temperature", "Kanal 1", "date"}) EXPECT_FALSE(channel_quantity(n)) << n;
}

TEST(Units, NewUnitsWithTheirDefiningFactors) {
  auto si = [](Quantity q, const char* u) { return find_unit(q, u).value().to_si; };
  EXPECT_DOUBLE_EQ(si(Quantity::force, "daN"), 10.0);
  EXPECT_DOUBLE_EQ(si(Quantity::force, "kgf"), 9.80665);
  EXPECT_DOUBLE_EQ(si(Quantity::force, "lbf"), 4.4482216152605);
  EXPECT_DOUBLE_EQ(si(Quantity::force, "kip"), 4448.2216152605);
  EXPECT_DOUBLE_EQ(si(Quantity::length, "in"), 0.0254);
  EXPECT_DOUBLE_EQ(si(Quantity::length, "mil"), 2.54e-5);
  EXPECT_DOUBLE_EQ(si(Quantity::time, "\xc2\xb5s"), 1e-6);
  EXPECT_DOUBLE_EQ(si(Quantity::time, "us"), 1e-6);
  EXPECT_DOUBLE_EQ(si(Quantity::time, "min"), 60.0);
  // Only the SI multiples are guessed for a file that writes no unit.
  for (auto q : kChannels)
    for (const auto& u : units_of(q)) {
      const double l = std::log10(u.to_si);
      EXPECT_EQ(u.guessed, std::abs(l - std::round(l / 3) * 3) < 1e-12) << u.name;
    }
}

// json_rows_fuzz's first find: a number beyond a double is nlohmann's out_of_range, not a parse
// error; it must be an Error naming the file, not a terminate.
TEST(JsonRows, OverflowingNumbersAndOtherDamageAreErrors) {
  const auto dir = test::scratch_dir("json-rows");
  auto refused = [&](const std::string& text, const std::string& needle) {
    test::write(dir / "r.json", text);
    try {
      read_json_rows(dir / "r.json", std::nullopt);
      ADD_FAILURE() << "read: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("r.json"), std::string::npos) << e.what();
    }
  };
  refused("[[0.0, 3e50349, 1]]", "unreadable JSON");
  refused("[[0.0, 1,", "malformed JSON");
  refused("{\"a\": [[1, 2]], \"b\": [[3, 4]]}", "several arrays");
  refused("[[1, {\"x\": 2}]]", "expected numbers, strings or null");
  test::write(dir / "ok.json", "{\"meta\": 1, \"rows\": [{\"t\": 0, \"x\": null}, {\"t\": 0.5, \"x\": 2}]}");
  const Grid g = read_json_rows(dir / "ok.json", std::nullopt);
  ASSERT_EQ(g.rows.size(), 3u);  // the keys as the header row, then the two rows
  EXPECT_EQ(g.rows[0][1].text, "x");
  EXPECT_FALSE(g.rows[1][1].value);  // null: a gap
  EXPECT_EQ(g.rows[2][0].value, 0.5);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace uicfit::io
