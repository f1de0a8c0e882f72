// The one CSV dialect (orchestrator/views/csv.hpp) against hand-written bytes: RFC 4180 quoting,
// CRLF line ends, the number format with NaN and infinities, booleans; and the store's rows
// in the API's columns (orchestrator/views/store_csv.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "orchestrator/views/csv.hpp"
#include "orchestrator/views/store_csv.hpp"

namespace {

using namespace wetsweep;

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kNaN = std::nan("");

TEST(Csv, FieldsQuotedOnlyWhenNeeded) {
    EXPECT_EQ(csv_field("plain text"), "plain text");  // a space needs no quotes
    EXPECT_EQ(csv_field(""), "");
    EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
    EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    EXPECT_EQ(csv_field("\""), "\"\"\"\"");
    EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
    EXPECT_EQ(csv_field("cr\rhere"), "\"cr\rhere\"");
    EXPECT_EQ(csv_field("t_max 400; F > 1.5"), "t_max 400; F > 1.5");
}

TEST(Csv, NumbersShortestRoundTripNaNEmptyInfinityNamed) {
    EXPECT_EQ(csv_number(42), "42");
    EXPECT_EQ(csv_number(-3), "-3");
    EXPECT_EQ(csv_number(0), "0");
    EXPECT_EQ(csv_number(1.189), "1.189");
    EXPECT_EQ(csv_number(0.1), "0.1");
    EXPECT_EQ(csv_number(1.0 / 3), "0.3333333333333333");
    EXPECT_EQ(csv_number(2.5e20), "2.5e+20");
    EXPECT_EQ(csv_number(1e-5), "1e-05");
    EXPECT_EQ(csv_number(kNaN), "");
    EXPECT_EQ(csv_number(kInf), "inf");
    EXPECT_EQ(csv_number(-kInf), "-inf");
    // Round trip: the text reads back as the same double.
    for (double v : {1.8992859941912297, 0.0625, 6.02214076e23, 5e-324})
        EXPECT_EQ(std::strtod(csv_number(v).c_str(), nullptr), v) << csv_number(v);
}

TEST(Csv, WriterRowsEndInCrlfWithEveryKindOfField) {
    CsvWriter w({"id", "name", "x", "ok", "note"});
    w.integer(7).text("a,b").number(0.5).boolean(true).text("line1\nline2");
    w.end_row();
    w.integer(-1).text("q\"uote").number(kNaN).boolean(false).empty();
    w.end_row();
    w.unsigned_integer(18446744073709551615ull).text("").number(kInf).boolean(true).text("\r");
    w.end_row();
    EXPECT_EQ(w.str(),
              "id,name,x,ok,note\r\n"
              "7,\"a,b\",0.5,true,\"line1\nline2\"\r\n"
              "-1,\"q\"\"uote\",,false,\r\n"
              "18446744073709551615,,inf,true,\"\r\"\r\n");
}

TEST(Csv, HeaderAloneIsOneLine) {
    CsvWriter w({"a", "b,c"});
    EXPECT_EQ(w.str(), "a,\"b,c\"\r\n");
}

TEST(Csv, PointRowInTheApiColumns) {
    PointRow p;
    p.id = 3;
    p.study_id = 1;
    p.idx = 1;
    p.L = 20;
    p.h = 5;
    p.E_cb = 0.375;
    p.s_cb = 0.0625;
    p.N = 1200;
    p.seed = 77;
    p.status = WorkStatus::Complete;
    p.round = 4;
    p.bracketed = false;
    p.F_ex = 0.5;
    p.lo = 0.25;
    p.hi = kInf;  // open: only a lower bound
    p.w = kNaN;
    p.w_rel = kNaN;
    p.runs = 12;
    p.undecided = 2;
    p.cpu_s = 30.5;
    p.stop_reason = "max_runs, budget";
    CsvWriter w(point_csv_columns());
    point_csv_fields(w, p);
    w.end_row();
    EXPECT_EQ(w.str(),
              "point_id,idx,L,h,E_cb,s_cb,N,seed,status,round,bracketed,F_ex,lo,hi,F_ex_L,w,w_rel,runs,undecided,cpu_s,"
              "stop_reason\r\n"
              "3,1,20,5,0.375,0.0625,1200,77,complete,4,false,0.5,0.25,inf,10,,,12,2,30.5,\"max_runs, budget\"\r\n");

    // Unknown F_ex: lo, hi and F_ex L are empty whatever the row holds.
    p.F_ex = kNaN;
    CsvWriter u(point_csv_columns());
    point_csv_fields(u, p);
    u.end_row();
    EXPECT_NE(u.str().find(",false,,,,,,,12,"), std::string::npos) << u.str();
}

TEST(Csv, RunRowInTheApiColumns) {
    RunRow r;
    r.id = 9;
    r.round = 2;
    r.F = 1.25;
    r.seed = 5;
    r.status = RunStatus::Done;
    r.outcome = Outcome::Undecided;
    r.stop_reason = "t_max";
    r.t_decided = 12;  // not decided: left empty
    r.t_end = 400;
    r.events = 123456;
    r.cpu_s = 1.5;
    r.wall_s = 1.75;
    r.attempts = 1;
    r.host = "node-1";
    CsvWriter w(run_csv_columns());
    run_csv_fields(w, 4, r);
    w.end_row();
    r.status = RunStatus::Queued;
    r.outcome = Outcome::Flowing;  // not done: no outcome, no times
    run_csv_fields(w, 4, r);
    w.end_row();
    EXPECT_EQ(w.str(),
              "point_id,round,run_id,F,seed,status,outcome,stop_reason,t_decided,t_end,events,cpu_s,wall_s,attempts,"
              "host\r\n"
              "4,2,9,1.25,5,done,undecided,t_max,,400,123456,1.5,1.75,1,node-1\r\n"
              "4,2,9,1.25,5,queued,,t_max,,,123456,1.5,1.75,1,node-1\r\n");
}

}  // namespace
