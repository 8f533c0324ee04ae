#include "sati/planning/collision_matrix.h"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

namespace sati::planning {
namespace fs = std::filesystem;

namespace {

constexpr int kCacheFormat = 2;

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotLoadError("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/* FNV-1a, 64 bit: a content key for the cache, not a security measure. */
std::uint64_t Fnv1a(const std::string& bytes, std::uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string CacheKey(const RobotModel& model, const std::string& srdf_path,
                     const CollisionParams& collision, const CollisionMatrixParams& params) {
  std::ostringstream meta;
  meta << kCacheFormat << '|' << static_cast<int>(collision.shape) << '|' << params.samples << '|'
       << params.always_fraction << '|' << params.seed << '|' << params.never_requires_separation;
  std::uint64_t h = Fnv1a(ReadBytes(model.urdf_path()));
  if (!srdf_path.empty()) h = Fnv1a(ReadBytes(srdf_path), h);
  h = Fnv1a(meta.str(), h);
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::vector<fs::path> CacheCandidates(const RobotModel& model, const std::string& key,
                                      const CollisionMatrixParams& params) {
  const fs::path urdf(model.urdf_path());
  const std::string file = "." + urdf.filename().string() + ".sati-acm-" + key + ".json";
  std::vector<fs::path> out = {urdf.parent_path() / file};
  fs::path fallback = params.fallback_cache_dir;
  if (fallback.empty()) {
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) {
      fallback = fs::path(xdg) / "sati";
    } else if (const char* home = std::getenv("HOME"); home && *home) {
      fallback = fs::path(home) / ".cache" / "sati";
    }
  }
  if (!fallback.empty()) out.push_back(fallback / file);
  return out;
}

bool ReadCache(const fs::path& path, const RobotModel& model, AllowedCollisions& acm) {
  std::ifstream in(path);
  if (!in) return false;
  try {
    const auto j = nlohmann::json::parse(in);
    for (const auto& p : j.at("disabled")) {
      const int a = model.FindLink(p.at(0).get<std::string>());
      const int b = model.FindLink(p.at(1).get<std::string>());
      if (a < 0 || b < 0) return false;
      acm.Disable(a, b, p.at(2).get<std::string>());
    }
    return true;
  } catch (const std::exception&) {
    return false;  // a corrupt cache is recomputed, not an error
  }
}

bool WriteCache(const fs::path& path, const RobotModel& model, const AllowedCollisions& acm) {
  nlohmann::json j;
  j["format"] = kCacheFormat;
  j["urdf"] = model.urdf_path();
  j["disabled"] = nlohmann::json::array();
  for (const auto& p : acm.pairs()) {
    j["disabled"].push_back({model.links()[p.link1].name, model.links()[p.link2].name, p.reason});
  }
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  const fs::path tmp = path.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp);
    if (!out) return false;
    out << j.dump(1);
    if (!out) return false;
  }
  fs::rename(tmp, path, ec);  // atomic: a concurrent reader never sees half a file
  if (ec) fs::remove(tmp, ec);
  return !ec;
}

/* Adjacent pairs as MoveIt counts them: a link and its nearest ancestor that has geometry. */
void DisableAdjacent(const RobotModel& model, const CollisionChecker& checker,
                     AllowedCollisions& acm) {
  const auto& links = model.links();
  for (std::size_t l = 1; l < links.size(); ++l) {
    int parent = links[l].parent_link;
    acm.Disable(static_cast<int>(l), parent, "Adjacent");
    while (parent >= 0 && !checker.HasGeometry(parent)) {
      parent = links[parent].parent_link;
      if (parent >= 0) acm.Disable(static_cast<int>(l), parent, "Adjacent");
    }
  }
}

void DisableBySampling(const RobotModel& model, const CollisionChecker& checker,
                       const CollisionMatrixParams& params, AllowedCollisions& acm) {
  const int n = static_cast<int>(model.links().size());
  for (const auto& [a, b] : checker.CollidingLinkPairs(model.DefaultState())) {
    acm.Disable(a, b, "Default");
  }
  std::vector<int> hits(static_cast<std::size_t>(n) * n, 0);
  std::vector<int> nears(static_cast<std::size_t>(n) * n, 0);
  std::vector<std::pair<int, int>> near;
  std::mt19937 rng(params.seed);
  Eigen::VectorXd q(model.num_variables());
  for (int s = 0; s < params.samples; ++s) {
    for (int v = 0; v < model.num_variables(); ++v) {
      const auto& var = model.variables()[v];
      q[v] = std::uniform_real_distribution<double>(var.lower, var.upper)(rng);
    }
    for (const auto& [a, b] : checker.CollidingLinkPairs(q, &near)) ++hits[a * n + b];
    for (const auto& [a, b] : near) ++nears[a * n + b];
  }
  for (int a = 0; a < n; ++a) {
    if (!checker.HasGeometry(a)) continue;
    for (int b = a + 1; b < n; ++b) {
      if (!checker.HasGeometry(b) || acm.disabled(a, b)) continue;
      const int h = hits[a * n + b];
      if (h == 0 && (!params.never_requires_separation || nears[a * n + b] == 0)) {
        acm.Disable(a, b, "Never");
      } else if (h >= params.always_fraction * params.samples) {
        acm.Disable(a, b, "Always");
      }
    }
  }
}

}  // namespace

CollisionMatrixResult ComputeCollisionMatrix(const RobotModel& model,
                                             const CollisionChecker& checker,
                                             const std::string& srdf_path,
                                             const CollisionParams& collision,
                                             const CollisionMatrixParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(model.links().size());
  CollisionMatrixResult result;
  result.allowed = AllowedCollisions(n);
  const auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const std::string key = CacheKey(model, srdf_path, collision, params);
  const auto candidates = CacheCandidates(model, key, params);
  if (params.use_cache) {
    for (const auto& path : candidates) {
      AllowedCollisions cached(n);
      if (ReadCache(path, model, cached)) {
        result.allowed = cached;
        result.source = "cache";
        result.cache_path = path.string();
        result.seconds = seconds();
        return result;
      }
    }
  }
  for (const auto& [a, b] : model.srdf_disabled_pairs()) result.allowed.Disable(a, b, "User");
  DisableAdjacent(model, checker, result.allowed);
  DisableBySampling(model, checker, params, result.allowed);
  result.source = "computed";
  if (params.use_cache) {
    result.source = "computed (cache not writable)";
    for (const auto& path : candidates) {
      if (WriteCache(path, model, result.allowed)) {
        result.source = "computed";
        result.cache_path = path.string();
        break;
      }
    }
  }
  result.seconds = seconds();
  return result;
}

}  // namespace sati::planning
