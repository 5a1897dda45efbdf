#include "server/artifact_check.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "protocol/run_params.hpp"
#include "protocol/simple_shear.hpp"
#include "server/result_check.hpp"
#include "study/study_error.hpp"
#include "study/study_runs.hpp"

namespace granular::server {

namespace {

// The run's parameters from the store. A stored text that does not hash to its run's hash is
// the server's fault, not the upload's: std::runtime_error (INTERNAL), never a refusal.
RunParams params_of(const db::RunRecord& run) {
  try {
    return canonical_run_params(run.params_text, run.params_hash);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("the stored parameters of run " + run.id +
                             " are damaged: " + e.what());
  }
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
    throw StudyError("archive", "the archive's parameter text (" +
                                    std::to_string(s.header.params_text.size()) +
                                    " bytes) is not run " + run.id + "'s (" +
                                    std::to_string(run.params_text.size()) +
                                    " bytes), although the hashes agree");
  // The header's copies of the parameters must be the run's too: frame queries and tools read
  // them (the frames' grain count is checked against `particles` by archive::verify).
  const RunParams p = params_of(run);
  const auto differs = [&](const std::string& field, const std::string& got,
                           const std::string& want) {
    throw StudyError("archive", "the archive's header has " + field + " " + got + ", run " +
                                    run.id + " has " + want);
  };
  if (s.header.particles != p.particles)
    differs("particles", std::to_string(s.header.particles), std::to_string(p.particles));
  if (s.header.seed != p.seed)
    differs("seed", std::to_string(s.header.seed), std::to_string(p.seed));
  if (!(s.header.size_span == p.size_span))
    differs("size_span", exact(s.header.size_span), exact(p.size_span));
  if (s.header.shape_case != to_string(p.shape_case))
    differs("case", "\"" + s.header.shape_case + "\"",
            std::string("\"") + to_string(p.shape_case) + "\"");
}

void check_checkpoint(const std::filesystem::path& file, const db::RunRecord& run) {
  const RunParams params = params_of(run);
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
    throw StudyError(field, field + " " + exact(got.mean()) + " +- " + exact(got.std()) +
                                " is not the archive's " + exact(stored.mean) + " +- " +
                                exact(stored.std));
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
                                  const std::filesystem::path& archive_file) {
  // The record says the file is there: its absence is the server's fault.
  if (!std::filesystem::exists(archive_file))
    throw std::runtime_error("the recorded archive " + archive_file.string() + " is missing");
  std::optional<SteadyState> steady;
  try {
    const archive::Reader r = archive::Reader::open(archive_file);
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
    throw StudyError("from_strain", "from_strain " + exact(result.from_strain()) +
                                        " is not the archive's " + exact(steady->from_strain));
  same_mean(result.solid_fraction(), steady->solid_fraction, "solid_fraction");
  same_mean(result.q_over_p(), steady->q_over_p, "q_over_p");
  same_mean(result.p(), steady->p, "p");
  same_mean(result.coordination(), steady->coordination, "coordination");
  same_mean(result.floating_fraction(), steady->floating_fraction, "floating_fraction");
}

}  // namespace granular::server
