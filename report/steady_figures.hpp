// The report's figures of steady-state values against the size span S (docs/campaign.md):
// solid fraction, q/p, coordination number Z and the proportion of floating grains c0, one
// series per case (0: case A, 1: case B), with error bars, the paper's stated values and, per
// trend the paper states, whether these runs reproduce it (report/trend_check.hpp).
//
// Error bars. With two or more seeds at a (case, S), the bar is twice the standard error of
// the mean over the seeds. With one seed it is the standard deviation of the run's values over
// its steady window: that measures the fluctuation in time, not the scatter between samples,
// and the figure says so.
#pragma once

#include <string>
#include <vector>

#include "protocol/run_params.hpp"
#include "report/figure.hpp"

namespace granular::report {

// One run's steady state, as the service's results give it.
struct RunSteady : RunKey {
  MeanStd solid_fraction, q_over_p, coordination, floating_fraction;
};

// The four figures, in the order above. Throws std::invalid_argument for what distinct_runs
// refuses and for a non-finite value (naming the run).
std::vector<Figure> steady_figures(const std::vector<RunSteady>& runs);

}  // namespace granular::report
