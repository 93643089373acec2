// Progress: a bar with an ETA on a terminal; off one, a line at most every kLineSeconds and none
// for a stage that ends sooner. The clock is a fake one, moved by the test: nothing is timed.
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "core/progress.hpp"

using pp::Progress;

namespace {

struct FakeRun {
    Progress::Clock::time_point t{};
    std::vector<std::string> out;
    Progress make(size_t total, Progress::Style style) {
        return Progress(
            "render", total, style, [this](const std::string& s) { out.push_back(s); }, [this] { return t; });
    }
    void wait(double seconds) {
        t += std::chrono::duration_cast<Progress::Clock::duration>(std::chrono::duration<double>(seconds));
    }
};

} // namespace

TEST_CASE("the ETA is the time left at the mean rate so far", "[progress]") {
    CHECK(Progress::eta(0, 100, 5.0) < 0.0); // nothing done: no estimate
    CHECK(Progress::eta(25, 100, 10.0) == Approx(30.0));
    CHECK(Progress::eta(50, 100, 20.0) == Approx(20.0));
    CHECK(Progress::eta(100, 100, 20.0) == 0.0);
    CHECK(Progress::eta(150, 100, 20.0) == 0.0); // more than the total: done
    CHECK(Progress::duration(0.4) == "0 s");
    CHECK(Progress::duration(59.4) == "59 s");
    CHECK(Progress::duration(245) == "4 min 05 s");
    CHECK(Progress::duration(7380) == "2 h 03 min");
}

TEST_CASE("off a terminal, a stage shorter than the line interval prints nothing", "[progress]") {
    FakeRun run;
    {
        Progress p = run.make(1000, Progress::Style::Lines);
        for (int k = 0; k < 1000; ++k) {
            run.wait(0.9 * Progress::kLineSeconds / 1000);
            p.advance();
        }
    }
    CHECK(run.out.empty());
}

TEST_CASE("off a terminal, lines come no closer than the interval, with the ETA, and one ends the stage",
          "[progress]") {
    FakeRun run;
    const double step = 0.25; // seconds per item: 400 items take 100 s
    {
        Progress p = run.make(400, Progress::Style::Lines);
        for (int k = 0; k < 400; ++k) {
            run.wait(step);
            p.advance();
        }
        p.finish();
    }
    // 100 s of work: a line at 10, 20, ... 90 s (none at 100 s: the last line says done).
    REQUIRE(run.out.size() == 10);
    CHECK(run.out[0] == "probeplace: render 40/400 (10.0 %), 10 s, ETA 1 min 30 s\n");
    CHECK(run.out[4] == "probeplace: render 200/400 (50.0 %), 50 s, ETA 50 s\n");
    CHECK(run.out.back() == "probeplace: render 400/400 (100.0 %), done in 1 min 40 s\n");
    for (const std::string& line : run.out)
        CHECK(line.find('\r') == std::string::npos); // whole lines, nothing redrawn in a log
}

TEST_CASE("a burst of work after a stall gives one line, not one per item", "[progress]") {
    FakeRun run;
    Progress p = run.make(100, Progress::Style::Lines);
    run.wait(3 * Progress::kLineSeconds);
    for (int k = 0; k < 50; ++k)
        p.advance();
    CHECK(run.out.size() == 1);
    run.wait(Progress::kLineSeconds / 2);
    p.advance();
    CHECK(run.out.size() == 1);
    run.wait(Progress::kLineSeconds / 2);
    p.advance();
    CHECK(run.out.size() == 2);
}

TEST_CASE("on a terminal, a bar with the ETA redrawn in place, ended by a newline", "[progress]") {
    FakeRun run;
    {
        Progress p = run.make(10, Progress::Style::Bar);
        for (int k = 0; k < 5; ++k) {
            run.wait(2.0);
            p.advance();
        }
        CHECK(run.out.back().rfind('\r', 0) == 0);
        CHECK(run.out.back().find("5/10 10 s, ETA 10 s") != std::string::npos);
        CHECK(run.out.back().find('\n') == std::string::npos);
    }
    CHECK(run.out.back().find("done in 10 s") != std::string::npos);
    CHECK(run.out.back().back() == '\n');
    FakeRun off;
    {
        Progress p = off.make(10, Progress::Style::Off);
        off.wait(100);
        p.advance(10);
    }
    CHECK(off.out.empty());
}
