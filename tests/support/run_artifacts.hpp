// What a worker uploads, made without simulating: a real archive of a run (its header, no
// frames, the result's steady state) and a real checkpoint of its sample before compression,
// as the server checks them (server/artifact_check.hpp). And the upload itself, through the
// WorkerService stub.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "archive/archive.hpp"
#include "granular/v1/service.grpc.pb.h"
#include "protocol/simple_shear.hpp"
#include "study/sha256.hpp"
#include "study/study_runs.hpp"
#include "tests/support/archive_fixtures.hpp"

namespace granular::testing {

using archive::testing::hand_row;
using archive::testing::TempDir;

inline SteadyState steady_of(const v1::RunResult& r) {
  SteadyState s;
  s.rows = r.rows();
  s.from_strain = r.from_strain();
  const auto copy = [](const v1::MeanStd& from, MeanStd& to) {
    to.mean = from.mean();
    to.std = from.std();
  };
  copy(r.solid_fraction(), s.solid_fraction);
  copy(r.q_over_p(), s.q_over_p);
  copy(r.p(), s.p);
  copy(r.coordination(), s.coordination);
  copy(r.floating_fraction(), s.floating_fraction);
  return s;
}

inline std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The archive a worker would upload for the run `a` with `result` (finished: complete).
inline std::string archive_bytes(const v1::RunAssignment& a, const v1::RunResult& result,
                                 bool finished = true) {
  TempDir dir;
  archive::ArchiveHeader h;
  h.software_version = "test";
  h.study_json = "{}";
  h.run_name = a.name();
  h.params_hash = a.params_hash();
  h.params_text = a.params_text();
  h.particles = a.study().particles();
  h.size_span = a.size_span();
  h.seed = a.seed();
  h.shape_case = "A";
  archive::Writer w = archive::Writer::create(dir / "archive.h5", h);
  if (finished) {
    w.write_results(steady_of(result), {}, "{}");
    w.finish();
  } else {
    w.append_series(hand_row(1));
  }
  return file_bytes(dir / "archive.h5");
}

// A real checkpoint of the run's sample, followed by `padding` bytes (the server reads only a
// checkpoint's header, so padding makes checkpoints of one run that differ).
inline std::string checkpoint_bytes(const v1::RunAssignment& a, const std::string& padding = "") {
  const RunParams params = canonical_run_params(a.params_text(), a.params_hash());
  std::ostringstream out;
  SimpleShear(params).save_checkpoint(out);
  return out.str() + padding;
}

// The first message of an upload: the header announcing `content`.
inline v1::ArtifactChunk artifact_header_chunk(const std::string& worker, const std::string& run,
                                               const std::string& kind,
                                               const std::string& content) {
  v1::ArtifactChunk chunk;
  v1::ArtifactHeader* h = chunk.mutable_header();
  h->set_worker_id(worker);
  h->set_run_id(run);
  h->set_kind(kind);
  h->set_size(std::int64_t(content.size()));
  h->set_sha256(sha256_hex(content));
  return chunk;
}

inline grpc::Status upload_artifact(v1::WorkerService::Stub& stub, const std::string& worker,
                                    const std::string& run, const std::string& kind,
                                    const std::string& content) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  v1::UploadArtifactResponse resp;
  auto writer = stub.UploadArtifact(&ctx, &resp);
  writer->Write(artifact_header_chunk(worker, run, kind, content));
  v1::ArtifactChunk data;
  data.set_data(content);
  writer->Write(data);
  writer->WritesDone();
  return writer->Finish();
}

}  // namespace granular::testing
