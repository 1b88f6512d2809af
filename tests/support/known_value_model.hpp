// A model whose outputs are known by hand, for tests that check the numbers
// downstream of the engine (Monitor's risk and bands, lsred's overrides).
#pragma once

#include "lsre/models/model_file.hpp"

namespace lsre::test {

/// The default architecture with random weights, except: the posterior head
/// always gives z = (posterior_z0, 0, ...), the prior head z = (prior_z0, 0,
/// ...), and the classifier reads z0 alone through ELUs kept in their linear
/// part (+10 on the way in, -10 at the end, exact in float for values with few
/// mantissa bits). So g_t = posterior_z0 on every filtered step and g =
/// prior_z0 on every rollout step, whatever the views, ego state and actions.
models::Model known_value_model(float posterior_z0, float prior_z0);

/// V_t of known_value_model by its formula, in double:
/// (g_t + prior_margin * sum_{k=1..K} gamma^k) / sum_{k=0..K} gamma^k.
double known_value(float margin_now, float prior_margin, int horizon, double gamma);

}  // namespace lsre::test
