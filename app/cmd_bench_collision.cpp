// hapticam bench collision PART --tool SPEC [--postures N] [--k 26] [--brute N] [--fcl-distance N]
//   [--tolerance MM] [--no-fcl] [--profile] [--json]
// Random postures near the surface (reference point offset by r along the surface normal of a
// random surface point, axis within 60 deg of the normal, fixed seed). Times each query kind on
// the same postures and prints median, p99 and max microseconds per query: exact (boolean and
// distance), points, gouge, triangle marking, brute force (all points, all triangles; on the
// first --brute postures), the points query's former k-DOP walk (points_kdop_tree), and FCL 0.7
// (BVHModel<OBBRSS> and BVHModel<KDOP<24>> against fcl::Cylinder for each shank/holder segment;
// distance on the first --fcl-distance postures), then how often they agree. --profile lists the slowest 1% of points queries with the tree nodes
// and points each tested, and the slowest 1% of markings with their work counts, page faults and
// their time when the markings are replayed alone (on stderr).
#include "app/bench_timing.h"
#include "app/command.h"
#include "app/part_source.h"
#include "model/collision/collision_internal.h"
#include "model/collision/collision_query.h"
#include "model/collision/triangle_marker.h"
#include "model/core/error.h"
#ifdef HC_HAVE_FCL
#include "app/fcl/fcl_bench.h"
#endif
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <sys/resource.h>
#include <time.h>

namespace {

using hc::app::Args;
using hc::InputError;
using hc::Vec3;
using Clock = std::chrono::steady_clock;

struct Posture {
  Vec3 ref, axis;
};

// Area-weighted random surface points, offset by `offset` along the face normal; axis uniform
// over the cap of half angle maxTiltDeg around the normal.
std::vector<Posture> makePostures(const hc::PartModel& part, size_t n, double offset, double maxTiltDeg,
                                  uint64_t seed) {
  const hc::TriMesh& mesh = part.mesh();
  const auto& normals = part.faceNormals();
  std::vector<double> cum(mesh.triangleCount());
  double total = 0;
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const double a = normals[t].squaredNorm() > 0.25
                         ? 0.5 * (mesh.corner(t, 1) - mesh.corner(t, 0)).cross(mesh.corner(t, 2) - mesh.corner(t, 0)).norm()
                         : 0.0;
    total += a;
    cum[t] = total;
  }
  if (!(total > 0)) throw InputError("part", "no triangle with a non-zero area");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<Posture> out;
  out.reserve(n);
  const double cosMax = std::cos(hc::deg2rad(maxTiltDeg));
  while (out.size() < n) {
    const double pick = u01(rng) * total;
    const size_t t = std::min(size_t(std::lower_bound(cum.begin(), cum.end(), pick) - cum.begin()), cum.size() - 1);
    double b1 = u01(rng), b2 = u01(rng);
    if (b1 + b2 > 1) {
      b1 = 1 - b1;
      b2 = 1 - b2;
    }
    const Vec3 p = mesh.corner(t, 0) + b1 * (mesh.corner(t, 1) - mesh.corner(t, 0)) +
                   b2 * (mesh.corner(t, 2) - mesh.corner(t, 0));
    const Vec3 nrm = normals[t];
    const double c = 1.0 - u01(rng) * (1.0 - cosMax); // uniform on the cap
    const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
    const double az = 2.0 * hc::kPi * u01(rng);
    const Vec3 e1 = nrm.unitOrthogonal(), e2 = nrm.cross(e1);
    out.push_back({p + offset * nrm, (c * nrm + s * (std::cos(az) * e1 + std::sin(az) * e2)).normalized()});
  }
  return out;
}

// Per-query times: the thread's CPU time (CLOCK_THREAD_CPUTIME_ID), which leaves out the time
// the scheduler gives other processes on a shared machine, and the wall time beside it.
using hc::app::percentile;
using hc::app::threadCpuUs;

struct Stat {
  std::string name;
  std::vector<double> us, wallUs;
  double pct(double q) const { return percentile(us, q); }
  double max() const { return us.empty() ? 0 : *std::max_element(us.begin(), us.end()); }
  double wallPct(double q) const { return percentile(wallUs, q); }
  double wallMax() const { return wallUs.empty() ? 0 : *std::max_element(wallUs.begin(), wallUs.end()); }
};

using hc::app::timed;

// Brute force over every mesh point: the minimum signed distance to the body segments.
double brutePoints(const hc::PartModel& part, const hc::geom::Frustum* f, int nf) {
  double best = hc::kInf;
  for (const Vec3& v : part.mesh().vertices)
    for (int i = 0; i < nf; ++i) best = std::min(best, hc::geom::frustumSdf(f[i], v));
  return best;
}

// Brute force over every triangle: the exact minimum of the body's signed distance (each
// triangle resolved when its cheap bound is below the running minimum).
double bruteTriangles(const hc::PartModel& part, const hc::detail::FrustumCtx* c, int nf) {
  double best = hc::kInf;
  const hc::TriMesh& mesh = part.mesh();
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const Vec3 &v0 = mesh.corner(t, 0), &v1 = mesh.corner(t, 1), &v2 = mesh.corner(t, 2);
    for (int i = 0; i < nf; ++i) {
      if (!(hc::detail::triangleLowerBound(c[i], v0, v1, v2) < best)) continue;
      best = std::min(best, hc::geom::triangleSdf(c[i].f, v0, v1, v2, best, false).value);
    }
  }
  return best;
}

// The points query as it was before the point layout (the baseline row points_kdop_tree): a
// depth-first walk of the k-DOP point tree, each node's bound against each segment's frustum
// (nodeBound), each leaf point against each live segment.
bool pointsKdopTree(const hc::PartModel& part, const hc::Tool& tool, const Vec3& ref, const Vec3& axis) {
  hc::BodySegment segs[hc::kMaxBodySegments];
  const int ns = tool.bodySegmentsInto(segs);
  const Vec3 tip = ref - tool.referenceHeight() * axis;
  const hc::KdopTree& tree = part.pointTree();
  if (tree.empty() || ns == 0) return false;
  hc::detail::FrustumCtx ctx[hc::kMaxBodySegments];
  for (int i = 0; i < ns; ++i) hc::detail::makeCtx(ctx[i], hc::detail::segmentFrustum(segs[i], tip, axis), tree.k());
  const auto& nodes = tree.nodes();
  const auto& prims = tree.primIndices();
  const auto& verts = part.mesh().vertices;
  uint32_t stack[128];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const uint32_t n = stack[--sp];
    uint32_t live = 0;
    for (int i = 0; i < ns; ++i)
      if (hc::detail::nodeBound(tree, n, ctx[i], 0.0) < 0) live |= 1u << i;
    if (!live) continue;
    const hc::KdopTree::Node& nd = nodes[n];
    if (nd.count == 0) {
      stack[sp++] = nd.first + 1;
      stack[sp++] = nd.first;
      continue;
    }
    for (uint32_t j = nd.first; j < nd.first + nd.count; ++j)
      for (int i = 0; i < ns; ++i)
        if ((live & (1u << i)) && hc::geom::frustumSdf(ctx[i].f, verts[prims[j]]) < 0) return true;
  }
  return false;
}

int runBenchCollision(Args& a) {
  const std::string partArg = a.positional("PART");
  const auto toolText = a.option("tool");
  const long n = a.integer("postures", 1000);
  const int k = int(a.integer("k", 26));
  const long nBrute = a.integer("brute", 20);
  const long nFclDist = a.integer("fcl-distance", 100);
  const double tolerance = a.number("tolerance", 0.05);
  const bool json = a.flag("json");
  const bool noFcl = a.flag("no-fcl");
  const bool profile = a.flag("profile");
  a.finish();
  if (!toolText) throw InputError("argument", "--tool SPEC is required (e.g. ball:d=6,flute=20,shank=40)");
  if (n < 1 || n > 10000000) throw InputError("argument", "--postures must be 1..10000000");
  if (nBrute < 0 || nFclDist < 0) throw InputError("argument", "--brute and --fcl-distance must be >= 0");
  if (!(tolerance >= 0)) throw InputError("argument", "--tolerance must be >= 0");
  hc::KdopTree::directions(k); // validates k
  const hc::Tool tool = hc::parseToolSpec(*toolText);

  hc::TriMesh mesh = hc::app::loadPart(partArg);
  hc::PartModelOptions opt;
  opt.k = k;
  auto t0 = Clock::now();
  const hc::PartModelPtr part = hc::PartModel::build(std::move(mesh), opt);
  const double buildMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  t0 = Clock::now();
  {
    hc::KdopTree pointsOnly;
    pointsOnly.buildPoints(part->mesh().vertices, k);
  }
  const double pointBuildMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  // A model from stored trees (what a project does on open): the checks and the point layout.
  double fromTreesMs = 0;
  {
    hc::PartModelTrees trees = part->exportTrees();
    hc::TriMesh copy = part->mesh();
    t0 = Clock::now();
    const hc::PartModelPtr again = hc::PartModel::fromTrees(std::move(copy), std::move(trees));
    fromTreesMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  }

  const std::vector<Posture> postures = makePostures(*part, size_t(n), tool.radius(), 60.0, 20261215);
  const std::vector<Posture> warm = makePostures(*part, 50, tool.radius(), 60.0, 7);
  hc::BodySegment segs[hc::kMaxBodySegments];
  const int ns = tool.bodySegmentsInto(segs);

  Stat sBool{"exact_bool", {}, {}}, sDist{"exact_distance", {}, {}}, sPts{"points", {}, {}},
      sPtsKdop{"points_kdop_tree", {}, {}}, sGouge{"gouge", {}, {}},
      sMark{"marking", {}, {}}, sBruteP{"brute_points", {}, {}}, sBruteT{"brute_triangles", {}, {}};
  hc::ExactRequest boolReq;
  boolReq.wantDistance = false;
  hc::PointsRequest ptsReq;
  hc::PointsResult ptsRes;
  hc::TriangleMarker marker(part);
  std::vector<uint32_t> newly;
  newly.reserve(1 << 16);
  for (const Posture& p : warm) { // touch the trees once; not timed
    hc::exactQuery(*part, tool, p.ref, p.axis);
    hc::pointsQuery(*part, tool, p.ref, p.axis, ptsReq, ptsRes);
  }
  std::vector<char> exBool(postures.size()), ptsHit(postures.size()), ptsKdop(postures.size());
  std::vector<double> exClear(postures.size());
  std::vector<uint32_t> ptsNodes(postures.size()), ptsTested(postures.size());
  std::vector<int> exSegment(postures.size());
  size_t marked = 0;
  // Per marking (profile): the marker's counters, the triangles it marked and the page faults
  // of the thread during it (getrusage outside the timed call).
  struct MarkProfile {
    hc::TriangleMarker::Stats stats;
    size_t newly = 0;
    long minflt = 0, majflt = 0;
  };
  std::vector<MarkProfile> markProf(profile ? postures.size() : 0);
  // The machine's floor (profile): a fixed spin of about 10 us of thread CPU time, timed the
  // same way right after each marking. What it loses to interrupts and to other processes'
  // cache traffic any query of that length loses too.
  long spinIters = 0;
  volatile double spinSink = 0;
  auto spin = [&](long iters) {
    double x = 1.0;
    for (long k = 0; k < iters; ++k) x = x * 1.0000001 + 1e-9; // a dependent chain: fixed cycles
    spinSink = x;
    return x;
  };
  Stat sFloor{"floor", {}, {}};
  if (profile) {
    double best = hc::kInf;
    for (int rep = 0; rep < 20; ++rep) {
      const double c0 = threadCpuUs();
      spin(100000);
      best = std::min(best, threadCpuUs() - c0);
    }
    spinIters = std::max(1l, long(100000 * 10.0 / std::max(best, 1e-3)));
  }
  auto faults = [](long& minflt, long& majflt) {
    rusage ru{};
    getrusage(RUSAGE_THREAD, &ru);
    minflt = ru.ru_minflt;
    majflt = ru.ru_majflt;
  };
  for (size_t i = 0; i < postures.size(); ++i) {
    const Posture& p = postures[i];
    exBool[i] = timed(sBool, [&] { return hc::exactQuery(*part, tool, p.ref, p.axis, boolReq).collides; });
    exClear[i] = timed(sDist, [&] {
      const hc::ExactResult r = hc::exactQuery(*part, tool, p.ref, p.axis);
      exSegment[i] = r.segment;
      return r.clearance;
    });
    ptsHit[i] = timed(sPts, [&] {
      hc::pointsQuery(*part, tool, p.ref, p.axis, ptsReq, ptsRes);
      return ptsRes.collides;
    });
    ptsKdop[i] = timed(sPtsKdop, [&] { return pointsKdopTree(*part, tool, p.ref, p.axis); });
    ptsNodes[i] = ptsRes.nodesVisited;
    ptsTested[i] = ptsRes.pointsTested;
    timed(sGouge, [&] { return hc::gougeQuery(*part, tool, p.ref, p.axis).depth; });
    long min0 = 0, maj0 = 0;
    if (profile) faults(min0, maj0);
    marked += timed(sMark, [&] { return marker.mark(tool, p.ref, p.axis, tolerance, newly); });
    if (profile) {
      MarkProfile& mp = markProf[i];
      faults(mp.minflt, mp.majflt);
      mp.minflt -= min0;
      mp.majflt -= maj0;
      mp.stats = marker.lastStats();
      mp.newly = newly.size();
      timed(sFloor, [&] { return spin(spinIters); });
    }
  }
  // Brute force on the first postures.
  const size_t nb = std::min(size_t(nBrute), postures.size());
  size_t agreeBrute = 0, agreeBruteP = 0;
  double worstBrute = 0;
  for (size_t i = 0; i < nb; ++i) {
    const Posture& p = postures[i];
    const Vec3 tip = p.ref - tool.referenceHeight() * p.axis;
    hc::detail::FrustumCtx ctx[hc::kMaxBodySegments];
    hc::geom::Frustum fr[hc::kMaxBodySegments];
    for (int s = 0; s < ns; ++s) {
      fr[s] = hc::detail::segmentFrustum(segs[s], tip, p.axis);
      hc::detail::makeCtx(ctx[s], fr[s], k);
    }
    const double bp = timed(sBruteP, [&] { return brutePoints(*part, fr, ns); });
    const double bt = timed(sBruteT, [&] { return bruteTriangles(*part, ctx, ns); });
    agreeBruteP += (bp < 0) == bool(ptsHit[i]);
    const double diff = std::abs(bt - exClear[i]);
    worstBrute = std::max(worstBrute, diff);
    agreeBrute += diff <= 1e-6 && (bt < 0) == bool(exBool[i]);
  }
  size_t agreeBoolDist = 0, agreePts = 0, agreePtsKdop = 0, exactHits = 0, ptsHits = 0;
  for (size_t i = 0; i < postures.size(); ++i) {
    agreeBoolDist += bool(exBool[i]) == (exClear[i] < 0);
    agreePts += exBool[i] == ptsHit[i];
    agreePtsKdop += ptsKdop[i] == ptsHit[i];
    exactHits += exBool[i] != 0;
    ptsHits += ptsHit[i] != 0;
  }

  std::vector<Stat> stats = {sBool, sDist, sPts, sPtsKdop, sGouge, sMark, sBruteP, sBruteT};
  nlohmann::json agreement;
  agreement["exact_bool_vs_exact_distance"] = double(agreeBoolDist) / double(postures.size());
  agreement["exact_vs_points"] = double(agreePts) / double(postures.size());
  agreement["points_vs_points_kdop_tree"] = double(agreePtsKdop) / double(postures.size());
  if (nb > 0) {
    agreement["exact_vs_brute_triangles"] = double(agreeBrute) / double(nb);
    agreement["exact_vs_brute_worst_mm"] = worstBrute;
    agreement["points_vs_brute_points"] = double(agreeBruteP) / double(nb);
  }
  double fclObbBuildMs = 0, fclKdopBuildMs = 0;
  (void)noFcl;
#ifdef HC_HAVE_FCL
  if (!noFcl) {
    std::vector<double> vtx(3 * part->mesh().vertexCount());
    for (size_t i = 0; i < part->mesh().vertexCount(); ++i)
      for (int c = 0; c < 3; ++c) vtx[3 * i + c] = part->mesh().vertices[i][c];
    std::vector<uint32_t> tri(3 * part->mesh().triangleCount());
    for (size_t i = 0; i < part->mesh().triangleCount(); ++i)
      for (int c = 0; c < 3; ++c) tri[3 * i + c] = part->mesh().triangles[i][c];
    auto cylinders = [&](const Posture& p, hc::fclbench::Cylinder* out) {
      const Vec3 tip = p.ref - tool.referenceHeight() * p.axis;
      for (int s = 0; s < ns; ++s) {
        const Vec3 b = tip + segs[s].s0 * p.axis;
        out[s] = hc::fclbench::Cylinder{{b.x(), b.y(), b.z()}, {p.axis.x(), p.axis.y(), p.axis.z()},
                                        segs[s].s1 - segs[s].s0, segs[s].r0};
      }
    };
    hc::fclbench::Cylinder cyl[hc::kMaxBodySegments];
    for (hc::fclbench::Bv bv : {hc::fclbench::Bv::Obbrss, hc::fclbench::Bv::Kdop24}) {
      const bool obb = bv == hc::fclbench::Bv::Obbrss;
      t0 = Clock::now();
      const hc::fclbench::Model model(vtx.data(), part->mesh().vertexCount(), tri.data(), part->mesh().triangleCount(), bv);
      (obb ? fclObbBuildMs : fclKdopBuildMs) = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      Stat sb{obb ? "fcl_obbrss_bool" : "fcl_kdop24_bool", {}, {}};
      size_t agree = 0;
      for (const Posture& p : warm) {
        cylinders(p, cyl);
        model.collide(cyl, ns);
      }
      for (size_t i = 0; i < postures.size(); ++i) {
        cylinders(postures[i], cyl);
        const bool hit = timed(sb, [&] { return model.collide(cyl, ns); });
        agree += hit == bool(exBool[i]);
      }
      agreement[std::string("exact_vs_") + sb.name] = double(agree) / double(postures.size());
      stats.push_back(sb);
      if (obb) {
        Stat sd{"fcl_obbrss_distance", {}, {}};
        const size_t nd = std::min(size_t(nFclDist), postures.size());
        size_t agreeD = 0, freeD = 0;
        for (size_t i = 0; i < nd; ++i) {
          cylinders(postures[i], cyl);
          const double d = timed(sd, [&] { return model.distance(cyl, ns); });
          if (exClear[i] > 1e-3) {
            ++freeD;
            agreeD += std::abs(d - exClear[i]) <= 1e-3 * std::max(1.0, exClear[i]);
          }
        }
        if (freeD) agreement["exact_vs_fcl_obbrss_distance_free_1e-3"] = double(agreeD) / double(freeD);
        stats.push_back(sd);
      }
    }
  }
#endif

  if (profile) {
    // The slowest 1% of points queries (at least 5) with their work counts, and the medians of
    // the counts over all postures for comparison.
    std::vector<size_t> order(postures.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t x, size_t y) { return sPts.us[x] > sPts.us[y]; });
    const size_t nSlow = std::min(order.size(), std::max<size_t>(5, order.size() / 100));
    auto median = [](std::vector<uint32_t> v) {
      std::sort(v.begin(), v.end());
      return v.empty() ? 0u : v[v.size() / 2];
    };
    std::fprintf(stderr, "points profile: median over all postures: %u nodes, %u points tested\n", median(ptsNodes),
                 median(ptsTested));
    for (int pass = 0; pass < 2; ++pass) {
      Stat alone{"alone", {}, {}};
      for (const Posture& p : postures)
        timed(alone, [&] {
          hc::pointsQuery(*part, tool, p.ref, p.axis, ptsReq, ptsRes);
          return ptsRes.collides;
        });
      std::vector<size_t> slowest;
      for (size_t i = 0; i < alone.us.size(); ++i)
        if (alone.us[i] > 20) slowest.push_back(i);
      std::fprintf(stderr, "points alone, pass %d: median %.2f p99 %.2f max %.2f us; over 20 us:", pass, alone.pct(0.5),
                   alone.pct(0.99), alone.max());
      for (size_t i : slowest) std::fprintf(stderr, " %zu (%.0f)", i, alone.us[i]);
      std::fprintf(stderr, "\n");
    }
    std::fprintf(stderr, "%8s %10s %10s %8s %10s %10s %12s %8s\n", "posture", "us", "rerun_min", "collides", "nodes",
                 "points", "clearance", "segment");
    for (size_t r = 0; r < nSlow; ++r) {
      const size_t i = order[r];
      // The same query again, 5 times with warm caches: the least time is its work without the
      // machine's noise.
      Stat again{"again", {}, {}};
      for (int rep = 0; rep < 5; ++rep)
        timed(again, [&] {
          hc::pointsQuery(*part, tool, postures[i].ref, postures[i].axis, ptsReq, ptsRes);
          return ptsRes.collides;
        });
      std::fprintf(stderr, "%8zu %10.2f %10.2f %8d %10u %10u %12.4f %8d\n", i, sPts.us[i], again.pct(0.0),
                   int(ptsHit[i]), ptsNodes[i], ptsTested[i], exClear[i], exSegment[i]);
    }

    // Marking: the same sequence replayed alone (marker cleared, nothing else between the
    // markings, so its data stay in cache), 3 passes; a posture slow in the bench but not here
    // waits on memory, one slow here too does much work.
    std::vector<double> aloneMin(postures.size(), hc::kInf);
    for (int pass = 0; pass < 3; ++pass) {
      marker.clear();
      Stat alone{"alone", {}, {}};
      size_t again = 0;
      for (const Posture& p : postures)
        again += timed(alone, [&] { return marker.mark(tool, p.ref, p.axis, tolerance, newly); });
      for (size_t i = 0; i < postures.size(); ++i) aloneMin[i] = std::min(aloneMin[i], alone.us[i]);
      std::fprintf(stderr, "marking alone, pass %d: median %.2f p99 %.2f max %.2f us; %zu triangles marked (in the bench %zu)\n",
                   pass, alone.pct(0.5), alone.pct(0.99), alone.max(), again, marked);
    }
    long faultPostures = 0, minTotal = 0, majTotal = 0;
    double worstNoFault = 0;
    for (size_t i = 0; i < postures.size(); ++i) {
      minTotal += markProf[i].minflt;
      majTotal += markProf[i].majflt;
      if (markProf[i].minflt + markProf[i].majflt > 0) ++faultPostures;
      else worstNoFault = std::max(worstNoFault, sMark.us[i]);
    }
    std::fprintf(stderr,
                 "marking: page faults during %ld of %zu markings (%ld minor, %ld major); max without a fault %.2f us; "
                 "alone (least of 3): max %.2f us\n",
                 faultPostures, postures.size(), minTotal, majTotal, worstNoFault,
                 *std::max_element(aloneMin.begin(), aloneMin.end()));
    std::fprintf(stderr, "floor: a fixed 10 us spin timed after each marking: median %.2f p99 %.2f max %.2f us\n",
                 sFloor.pct(0.5), sFloor.pct(0.99), sFloor.max());
    std::sort(order.begin(), order.end(), [&](size_t x, size_t y) { return sMark.us[x] > sMark.us[y]; });
    std::fprintf(stderr, "%8s %9s %9s %7s %7s %6s %6s %7s %6s %6s %6s %6s\n", "posture", "us", "alone", "newly",
                 "nodes", "full", "inside", "tested", "exact", "double", "minflt", "majflt");
    for (size_t r = 0; r < nSlow; ++r) {
      const size_t i = order[r];
      const MarkProfile& mp = markProf[i];
      std::fprintf(stderr, "%8zu %9.2f %9.2f %7zu %7u %6u %6u %7u %6u %6u %6ld %6ld\n", i, sMark.us[i], aloneMin[i],
                   mp.newly, mp.stats.nodes, mp.stats.fullSkips, mp.stats.inside, mp.stats.triangles, mp.stats.exact,
                   mp.stats.doubles, mp.minflt, mp.majflt);
    }
  }
  if (json) {
    nlohmann::json j;
    j["part"] = partArg;
    j["tool"] = hc::toolSpec(tool);
    j["k"] = k;
    j["triangles"] = part->mesh().triangleCount();
    j["points"] = part->mesh().vertexCount();
    j["postures"] = postures.size();
    j["build_ms"] = buildMs;
    j["point_tree_build_ms"] = pointBuildMs;
    j["from_trees_ms"] = fromTreesMs;
    j["fcl_obbrss_build_ms"] = fclObbBuildMs;
    j["fcl_kdop24_build_ms"] = fclKdopBuildMs;
    j["exact_collisions"] = exactHits;
    j["points_collisions"] = ptsHits;
    j["marked_triangles"] = marked;
    j["marking_tolerance_mm"] = tolerance;
    j["clock"] = "thread CPU time per query (CLOCK_THREAD_CPUTIME_ID); wall_* = steady clock";
    j["queries"] = nlohmann::json::array();
    for (const Stat& s : stats)
      j["queries"].push_back({{"name", s.name}, {"median_us", s.pct(0.5)}, {"p99_us", s.pct(0.99)},
                              {"max_us", s.max()}, {"n", s.us.size()}, {"wall_median_us", s.wallPct(0.5)},
                              {"wall_p99_us", s.wallPct(0.99)}, {"wall_max_us", s.wallMax()}});
    j["agreement"] = agreement;
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("part %s: %zu triangles, %zu points; k = %d; trees built in %.0f ms (point tree alone %.0f ms; "
                "model from stored trees %.0f ms)\n",
                partArg.c_str(), part->mesh().triangleCount(), part->mesh().vertexCount(), k, buildMs, pointBuildMs,
                fromTreesMs);
    std::printf("tool %s; %zu postures (ref offset r along the normal, axis within 60 deg); "
                "exact collisions %zu, points collisions %zu\n",
                hc::toolSpec(tool).c_str(), postures.size(), exactHits, ptsHits);
    std::printf("times per query in us: thread CPU time (median, p99, max), then wall clock\n");
    std::printf("%-22s %8s %11s %11s %11s %11s %11s %11s\n", "query", "n", "median", "p99", "max", "wall_med",
                "wall_p99", "wall_max");
    for (const Stat& s : stats)
      std::printf("%-22s %8zu %11.2f %11.2f %11.2f %11.2f %11.2f %11.2f\n", s.name.c_str(), s.us.size(), s.pct(0.5),
                  s.pct(0.99), s.max(), s.wallPct(0.5), s.wallPct(0.99), s.wallMax());
    for (auto it = agreement.begin(); it != agreement.end(); ++it)
      std::printf("agreement %s: %.6g\n", it.key().c_str(), it.value().get<double>());
#ifdef HC_HAVE_FCL
    std::printf("FCL builds: OBBRSS %.0f ms, KDOP<24> %.0f ms\n", fclObbBuildMs, fclKdopBuildMs);
#else
    std::printf("FCL: not built (libfcl-dev missing)\n");
#endif
  }
  return 0;
}

hc::app::CommandRegistrar s_reg{
    {"bench collision", "time the collision queries (exact, points, marking, brute force, FCL)",
     "bench collision PART --tool SPEC [--postures N] [--k 26] [--brute N] [--fcl-distance N] "
     "[--tolerance MM] [--no-fcl] [--profile] [--json]",
     runBenchCollision}};

} // namespace
