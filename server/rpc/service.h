#pragma once
/// The snowpile.v1.Snowpile service over the job queue. Errors use gRPC status
/// codes whose messages name the field (INVALID_ARGUMENT from the spec boundary).
#include <string>

#include "server/jobs/queue.h"
#include "snowpile/v1/service.grpc.pb.h"

namespace snowpile::rpc {

class SnowpileService final : public v1::Snowpile::Service {
 public:
  /// `token`: when not empty, every call must carry "authorization: Bearer <token>".
  SnowpileService(jobs::JobQueue& queue, std::string token);

  grpc::Status SubmitJob(grpc::ServerContext* context, const v1::SubmitJobRequest* request,
                         v1::SubmitJobResponse* response) override;
  grpc::Status GetJob(grpc::ServerContext* context, const v1::GetJobRequest* request, v1::Job* response) override;
  grpc::Status ListJobs(grpc::ServerContext* context, const v1::ListJobsRequest* request,
                        v1::ListJobsResponse* response) override;
  grpc::Status WatchJob(grpc::ServerContext* context, const v1::WatchJobRequest* request,
                        grpc::ServerWriter<v1::JobEvent>* writer) override;
  grpc::Status CancelJob(grpc::ServerContext* context, const v1::CancelJobRequest* request,
                         v1::CancelJobResponse* response) override;
  grpc::Status SubmitSweep(grpc::ServerContext* context, const v1::SubmitSweepRequest* request,
                           v1::SubmitSweepResponse* response) override;
  grpc::Status GetSweep(grpc::ServerContext* context, const v1::GetSweepRequest* request, v1::Sweep* response) override;
  grpc::Status GetParticles(grpc::ServerContext* context, const v1::GetParticlesRequest* request,
                            v1::Particles* response) override;

 private:
  grpc::Status authorize(const grpc::ServerContext* context) const;

  jobs::JobQueue& queue_;
  std::string token_;
};

}  // namespace snowpile::rpc
