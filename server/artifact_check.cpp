#include "server/artifact_check.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "protocol/simple_shear.hpp"
#include "study/study_error.hpp"
#include "study/study_runs.hpp"

namespace granular::server {

namespace {

std::string show(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void check_archive(const std::filesystem::path& file, const db::RunRecord& run,
                   const ArchiveVerifier& verify) {
  archive::ArchiveSummary s;
  try {
    s = verify(file);
  } catch (const archive::ArchiveError& e) {
    throw StudyError("archive", std::string("not a valid run archive: ") + e.what());
  }
  if (s.header.params_hash != run.params_hash)
    throw StudyError("archive", "the archive is of run parameters " + s.header.params_hash +
                                    ", run " + run.id + " has " + run.params_hash);
  if (s.header.params_text != run.params_text)
    throw StudyError("archive", "the archive's parameter text is not run " + run.id +
                                    "'s, although the hashes agree");
}

void check_checkpoint(const std::filesystem::path& file, const db::RunRecord& run) {
  const RunParams params = canonical_run_params(run.params_text, run.params_hash);
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read the uploaded checkpoint " + file.string());
  try {
    SimpleShear::check_checkpoint_header(in, params);
  } catch (const std::runtime_error& e) {
    throw StudyError("checkpoint", std::string(e.what()) + " (run " + run.id + ")");
  }
}

bool same(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}

void same_mean(const v1::MeanStd& got, const MeanStd& stored, const std::string& field) {
  if (!same(got.mean(), stored.mean) || !same(got.std(), stored.std))
    throw StudyError(field, field + " " + show(got.mean()) + " +- " + show(got.std()) +
                                " is not the archive's " + show(stored.mean) + " +- " +
                                show(stored.std));
}

}  // namespace

void check_artifact(const std::filesystem::path& file, const std::string& kind,
                    const db::RunRecord& run, const ArchiveVerifier& verify) {
  if (kind == "archive")
    check_archive(file, run, verify);
  else if (kind == "checkpoint")
    check_checkpoint(file, run);
  else
    throw StudyError("kind", "unknown artifact kind \"" + kind + "\"");
}

void check_result_against_archive(const v1::RunResult& result,
                                  const std::filesystem::path& archive) {
  std::optional<SteadyState> steady;
  try {
    const archive::Reader r = archive::Reader::open(archive);
    if (!r.complete())
      throw StudyError("archive",
                       "the run's archive is not complete: upload the finished "
                       "archive before the result");
    steady = r.steady_state();
  } catch (const archive::ArchiveError& e) {
    throw StudyError("archive", std::string("the run's archive cannot be read: ") + e.what());
  }
  if (!steady) throw StudyError("archive", "the run's archive holds no steady state");
  if (result.rows() != steady->rows)
    throw StudyError("rows", "rows " + std::to_string(result.rows()) + " is not the archive's " +
                                 std::to_string(steady->rows));
  if (!same(result.from_strain(), steady->from_strain))
    throw StudyError("from_strain", "from_strain " + show(result.from_strain()) +
                                        " is not the archive's " + show(steady->from_strain));
  same_mean(result.solid_fraction(), steady->solid_fraction, "solid_fraction");
  same_mean(result.q_over_p(), steady->q_over_p, "q_over_p");
  same_mean(result.p(), steady->p, "p");
  same_mean(result.coordination(), steady->coordination, "coordination");
  same_mean(result.floating_fraction(), steady->floating_fraction, "floating_fraction");
}

}  // namespace granular::server
