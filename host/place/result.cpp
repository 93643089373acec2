// The names of the result's enums, written here and nowhere else.
#include "place/result.hpp"

#include <type_traits>

#include "core/errors.hpp"

namespace pp {
namespace {

constexpr std::array<std::pair<ProbeSource, const char*>, 3> sourceNames{
    {{ProbeSource::Auto, "auto"}, {ProbeSource::Existing, "existing"}, {ProbeSource::Refine, "refine"}}};
constexpr std::array<std::pair<Representative, const char*>, 7> representativeNames{
    {{Representative::Medoid, "medoid"},
     {Representative::Mean, "mean"},
     {Representative::Lloyd, "lloyd"},
     {Representative::Existing, "existing"},
     {Representative::Refine, "refine"},
     {Representative::Artist, "artist"},
     {Representative::Room, "room"}}};

template <class E, size_t N> const char* nameOf(const std::array<std::pair<E, const char*>, N>& names, E e) {
    for (const auto& [v, n] : names)
        if (v == e) return n;
    return "?";
}

template <class E, size_t N>
std::optional<E> valueOf(const std::array<std::pair<E, const char*>, N>& names, std::string_view s) {
    for (const auto& [v, n] : names)
        if (s == n) return v;
    return std::nullopt;
}

} // namespace

const char* toString(ProbeSource s) {
    return nameOf(sourceNames, s);
}
const char* toString(Representative r) {
    return nameOf(representativeNames, r);
}
std::optional<ProbeSource> probeSourceFrom(std::string_view name) {
    return valueOf(sourceNames, name);
}
std::optional<Representative> representativeFrom(std::string_view name) {
    return valueOf(representativeNames, name);
}

nlohmann::json toJson(const StageCounts& counts) {
    nlohmann::json j = nlohmann::json::object();
    StageCounts::fields(counts, [&](const char* name, const auto& v) {
        if constexpr (std::is_same_v<std::decay_t<decltype(v)>, size_t>)
            j[name] = v;
        else if (v)
            j[name] = *v;
    });
    return j;
}

StageCounts stageCountsFrom(const nlohmann::json& j, const std::string& file) {
    StageCounts counts;
    if (!j.is_object()) throw InputError(file + ": counts: expected an object of counts");
    StageCounts::fields(counts, [&](const char* name, auto& v) {
        if (!j.contains(name)) return;
        const auto& n = j[name];
        if (!n.is_number_unsigned())
            throw InputError(file + ": counts." + name + ": expected a non-negative integer");
        v = n.get<size_t>();
    });
    return counts;
}

double PlacementResult::seconds(const std::string& stage) const {
    double s = 0;
    for (const auto& t : times)
        if (t.stage == stage) s += t.seconds;
    return s;
}

} // namespace pp
