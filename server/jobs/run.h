#pragma once
/// Runs one canonical job spec with the DEM core and returns its result message.
#include "server/dem/contact/pair_model.h"
#include "server/dem/run_control.h"
#include "snowpile/v1/result.pb.h"
#include "snowpile/v1/spec.pb.h"

namespace snowpile::jobs {

/// Runs `canonical` (see canonicalize()). Throws dem::NumericalFault on a numerical
/// fault, dem::Cancelled when cancelled, SpecError on a bad spec.
/// `output_dir`: where a repose job writes its particle files ("" for none).
v1::JobResult run_job(const v1::JobSpec& canonical, const dem::RunControl& control = {},
                      const std::string& output_dir = "");

/// The pair report of one interaction: E*, R*, Γ after rescale, pull-off force,
/// restitution and Tabor number (eq. 2.11), with a warning outside the model's regime.
v1::InteractionReport interaction_report(const std::string& a, const std::string& b,
                                         const dem::contact::ContactOptions& options,
                                         const dem::contact::PairParams& pair, double r_eff_m, double z0_m);

}  // namespace snowpile::jobs
