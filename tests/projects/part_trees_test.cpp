// The k-DOP tree cache in the project (schema v5, part_trees): built and stored on the first
// load, loaded afterwards with identical query answers; missing, stale and corrupt blobs are
// rebuilt (and said so); read-only opens never write; a version-4 file migrates.
#include "model/collision/collision_query.h"
#include "model/geom/shapes.h"
#include "project_test_util.h"
#include "projects/schema.h"
#include "projects/tree_codec.h"
#include <sqlite3.h>
#include <random>

namespace hc {
namespace {

using test::fileBytes;
using test::scratchPath;

void rawSql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err ? err : "") << " in " << sql.substr(0, 200);
  sqlite3_free(err);
  sqlite3_close(db);
}

ProjectId makeProject(const std::string& path, TriMesh mesh) {
  Project p = Project::create(path);
  PartInput in;
  in.name = "mould";
  in.mesh = std::move(mesh);
  return p.addPart(in);
}

// Same answers as a freshly built model on random postures above the surface.
void expectSameAsBuilt(const PartModel& loaded, const TriMesh& mesh) {
  const PartModelPtr built = PartModel::build(mesh);
  const Tool tool = parseToolSpec("ball:d=6,flute=20,shank=40,holder=30x40,clearance=0.2");
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 100; ++i) {
    const Vec3 ref(100 * u(rng), 100 * u(rng), -15 + 25 * u(rng));
    const Vec3 axis = Vec3(u(rng) - 0.5, u(rng) - 0.5, 1).normalized();
    ASSERT_EQ(exactQuery(loaded, tool, ref, axis).clearance, exactQuery(*built, tool, ref, axis).clearance) << i;
    EXPECT_EQ(gougeQuery(loaded, tool, ref, axis).depth, gougeQuery(*built, tool, ref, axis).depth) << i;
    EXPECT_EQ(pointsClearance(loaded, tool, ref, axis), pointsClearance(*built, tool, ref, axis)) << i;
  }
}

TEST(PartTrees, BuiltOnceThenLoaded) {
  const std::string path = scratchPath();
  const TriMesh mesh = makeMouldSurface(8000);
  const ProjectId id = makeProject(path, mesh);
  std::string note;
  {
    Project p = Project::open(path);
    const int64_t undoBefore = p.info().undoSteps;
    const std::string dumpBefore = p.dump();
    p.loadPartModel(id, {}, &note);
    EXPECT_EQ(note, "trees missing: rebuilt and stored");
    EXPECT_EQ(p.info().undoSteps, undoBefore); // a cache write, not a command
    EXPECT_EQ(p.dump(), dumpBefore);
  }
  Project p = Project::open(path);
  const PartModelPtr m = p.loadPartModel(id, {}, &note);
  EXPECT_EQ(note, "trees loaded");
  EXPECT_EQ(m->mesh().triangles, mesh.triangles);
  expectSameAsBuilt(*m, mesh);
  // Another k is stale: rebuilt with that k.
  PartModelOptions k14;
  k14.k = 14;
  EXPECT_EQ(p.loadPartModel(id, k14, &note)->triangleTree().k(), 14);
  EXPECT_EQ(note, "trees stale (k = 26, wanted 14): rebuilt and stored");
}

TEST(PartTrees, CorruptOrStaleBlobIsRebuilt) {
  const std::string path = scratchPath();
  const TriMesh mesh = makeMouldSurface(4000);
  const ProjectId id = makeProject(path, mesh);
  std::string note;
  Project::open(path).loadPartModel(id, {}, &note);
  ASSERT_EQ(note, "trees missing: rebuilt and stored");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"UPDATE part_trees SET data = substr(data, 1, 1000)", "trees invalid (tree blob truncated"},
      {"UPDATE part_trees SET data = X'00112233'", "trees invalid (not a tree blob"},
      // A node of the triangle tree overwritten with 0xFFFFFFFF: framing intact.
      {"UPDATE part_trees SET data = substr(data, 1, 300) || X'FFFFFFFF' || substr(data, 305)",
       "trees invalid ("},
      {"UPDATE part_trees SET data = data || X'00'", "trees invalid (1 bytes after the trees"},
      {"UPDATE part_trees SET mesh_hash = 'fnv1a64w:0000000000000000'", "trees stale (built from another mesh)"},
      {"DELETE FROM part_trees", "trees missing"},
  };
  for (const auto& [sql, why] : cases) {
    SCOPED_TRACE(sql);
    rawSql(path, sql);
    {
      Project p = Project::open(path);
      const PartModelPtr m = p.loadPartModel(id, {}, &note);
      EXPECT_EQ(note.substr(0, why.size()), why) << note;
      EXPECT_NE(note.find(": rebuilt and stored"), std::string::npos) << note;
      expectSameAsBuilt(*m, mesh);
    }
    Project::open(path).loadPartModel(id, {}, &note);
    EXPECT_EQ(note, "trees loaded");
  }
}

TEST(PartTrees, ReadOnlyOpenBuildsButNeverWrites) {
  const std::string path = scratchPath();
  const ProjectId id = makeProject(path, makeMouldSurface(2000));
  const std::string before = fileBytes(path);
  std::string note;
  {
    OpenOptions ro;
    ro.readOnly = true;
    Project p = Project::open(path, ro);
    p.loadPartModel(id, {}, &note);
    EXPECT_EQ(note, "trees missing: rebuilt");
    EXPECT_THROW(p.storePartTrees(id, *PartModel::build(p.loadMesh(id))), ProjectRequestError);
  }
  EXPECT_EQ(fileBytes(path), before);
}

TEST(PartTrees, StoreChecksTheMesh) {
  const std::string path = scratchPath();
  const ProjectId id = makeProject(path, makeMouldSurface(2000));
  Project p = Project::open(path);
  EXPECT_THROW(p.storePartTrees(id, *PartModel::build(makeMouldSurface(3000))), ProjectRequestError);
  p.storePartTrees(id, *PartModel::build(p.loadMesh(id)));
  std::string note;
  p.loadPartModel(id, {}, &note);
  EXPECT_EQ(note, "trees loaded");
  // Deleting the part (and dropping the history) collects its mesh and its trees.
  p.deletePart(id);
  p.clearHistory();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "SELECT count(*) FROM part_trees", -1, &s, nullptr);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int64(s, 0), 0);
  sqlite3_finalize(s);
  sqlite3_close(db);
}

// A version-4 file (no part_trees table) with a part: opens, migrates to 5, builds and stores
// the trees on the first load and loads them on the next.
TEST(PartTrees, MigratesFromVersion4) {
  const std::string path = scratchPath();
  createProjectFileAtVersion(path, 4);
  // One triangle (0,0,0) (1,0,0) (0,1,0), as version 4 stores it.
  rawSql(path, R"SQL(
INSERT INTO meshes(id, vertex_count, triangle_count, vertices, triangles) VALUES (1, 3, 1,
  X'000000000000000000000000000000000000000000000000000000000000F03F000000000000000000000000000000000000000000000000000000000000F03F0000000000000000',
  X'000000000100000002000000');
INSERT INTO parts(id, kind, name, mesh_id, created) VALUES (1, 'part', 'tri', 1, '2026-01-01T00:00:00Z');
)SQL");
  std::string note;
  {
    Project p = Project::open(path);
    EXPECT_EQ(p.schemaVersion(), 5);
    const PartModelPtr m = p.loadPartModel(1, {}, &note);
    EXPECT_EQ(note, "trees missing: rebuilt and stored");
    EXPECT_EQ(m->mesh().triangles.size(), 1u);
    EXPECT_NEAR(m->closestPoint(Vec3(0.25, 0.25, 2)).distance, 2.0, 1e-12);
  }
  Project p = Project::open(path);
  const PartModelPtr m = p.loadPartModel(1, {}, &note);
  EXPECT_EQ(note, "trees loaded");
  EXPECT_NEAR(m->closestPoint(Vec3(2, 0, 0)).distance, 1.0, 1e-12);
}

TEST(PartTrees, CodecFraming) {
  const PartModelPtr m = PartModel::build(makeMouldSurface(500));
  const auto blob = encodeTrees(m->exportTrees());
  const PartModelTrees t = decodeTrees(blob.data(), blob.size(), "x");
  EXPECT_EQ(t.triangles.slabs, m->triangleTree().exportData().slabs);
  EXPECT_EQ(t.points.prims, m->pointTree().primIndices());
  for (size_t cut : {size_t(0), size_t(3), size_t(10), size_t(40), blob.size() / 2, blob.size() - 1})
    EXPECT_THROW(decodeTrees(blob.data(), cut, "x"), InputError) << cut;
  EXPECT_NE(meshContentHash(makeMouldSurface(500)), meshContentHash(makeMouldSurface(800)));
  EXPECT_EQ(meshContentHash(m->mesh()), meshContentHash(makeMouldSurface(500)));
}

} // namespace
} // namespace hc
