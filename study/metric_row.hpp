// One time-series row as the service's MetricRow, from and to any row type with the same
// field names: the engine's SeriesRow (protocol/simple_shear.hpp) on the worker, the store's
// db::MetricRow on the server. One list of fields, so a new column is added in one place.
#pragma once

#include "granular/v1/service.pb.h"

namespace granular {

template <class Row>
v1::MetricRow to_metric_row(const Row& r) {
  v1::MetricRow m;
  m.set_step(r.step);
  m.set_strain(r.strain);
  m.set_time(r.time);
  m.set_solid_fraction(r.solid_fraction);
  m.set_sxx(r.sxx);
  m.set_syy(r.syy);
  m.set_sxy(r.sxy);
  m.set_p(r.p);
  m.set_q(r.q);
  m.set_q_over_p(r.q_over_p);
  m.set_coordination(r.coordination);
  m.set_floating_fraction(r.floating_fraction);
  m.set_wall_normal(r.wall_normal);
  m.set_wall_shear(r.wall_shear);
  m.set_nlgs_iterations(r.nlgs_iterations);
  m.set_nlgs_residual(r.nlgs_residual);
  m.set_max_penetration(r.max_penetration);
  m.set_kinetic_energy(r.kinetic_energy);
  m.set_balance_yy(r.balance_yy);
  m.set_balance_xy(r.balance_xy);
  m.set_unbalanced_mean(r.unbalanced_mean);
  m.set_unbalanced_max(r.unbalanced_max);
  m.set_capped_fraction(r.capped_fraction);
  return m;
}

template <class Row>
Row from_metric_row(const v1::MetricRow& m) {
  Row r;
  r.step = m.step();
  r.strain = m.strain();
  r.time = m.time();
  r.solid_fraction = m.solid_fraction();
  r.sxx = m.sxx();
  r.syy = m.syy();
  r.sxy = m.sxy();
  r.p = m.p();
  r.q = m.q();
  r.q_over_p = m.q_over_p();
  r.coordination = m.coordination();
  r.floating_fraction = m.floating_fraction();
  r.wall_normal = m.wall_normal();
  r.wall_shear = m.wall_shear();
  r.nlgs_iterations = m.nlgs_iterations();
  r.nlgs_residual = m.nlgs_residual();
  r.max_penetration = m.max_penetration();
  r.kinetic_energy = m.kinetic_energy();
  r.balance_yy = m.balance_yy();
  r.balance_xy = m.balance_xy();
  r.unbalanced_mean = m.unbalanced_mean();
  r.unbalanced_max = m.unbalanced_max();
  r.capped_fraction = m.capped_fraction();
  return r;
}

}  // namespace granular
