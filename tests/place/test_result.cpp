// The typed result: enum names and stage counts go to probes.json and back through one table.
#include <catch2/catch.hpp>

#include "core/errors.hpp"
#include "place/result.hpp"

using namespace pp;

TEST_CASE("probe source and representative names round-trip, unknown names do not", "[output]") {
    for (ProbeSource s : {ProbeSource::Auto, ProbeSource::Existing, ProbeSource::Refine})
        CHECK(probeSourceFrom(toString(s)) == s);
    for (Representative r :
         {Representative::Medoid, Representative::Mean, Representative::Lloyd, Representative::Existing,
          Representative::Refine, Representative::Artist, Representative::Room})
        CHECK(representativeFrom(toString(r)) == r);
    CHECK(std::string(toString(ProbeSource::Auto)) == "auto");
    CHECK(std::string(toString(Representative::Artist)) == "artist");
    CHECK(std::string(toString(Representative::Room)) == "room");
    CHECK_FALSE(probeSourceFrom("Auto"));
    CHECK_FALSE(representativeFrom("centroid"));
}

TEST_CASE("stage counts are written under their names and read back the same", "[output]") {
    StageCounts c;
    size_t k = 1;
    StageCounts::fields(c, [&](const char*, auto& v) { v = k++; }); // every field distinct
    const nlohmann::json j = toJson(c);
    CHECK(j.size() == k - 1);
    CHECK(j.at("grid_points") == c.gridPoints);
    CHECK(j.at("particles_blocked") == c.particles[size_t(Termination::Blocked)]);
    CHECK(j.at("baked_rendered") == *c.bakedRendered);
    const StageCounts back = stageCountsFrom(j, "probes.json");
    CHECK(toJson(back) == j);
    // Optional counts are absent until their stage runs, and read back absent.
    const StageCounts plain;
    CHECK_FALSE(toJson(plain).contains("edits"));
    CHECK_FALSE(stageCountsFrom(toJson(plain), "probes.json").edits);
    // A count that is not a count names the file and the field.
    nlohmann::json bad = j;
    bad["valid"] = -3;
    try {
        stageCountsFrom(bad, "x/probes.json");
        FAIL("no error");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find("x/probes.json: counts.valid: expected a non-negative integer") !=
              std::string::npos);
    }
}
