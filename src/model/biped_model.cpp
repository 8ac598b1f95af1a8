#include "model/biped_model.hpp"

namespace bipedmc {

BipedModel make_model(const BipedParams& params) {
  BipedModel model;
  model.params = params;
  const Vec5& m = params.m;
  const Vec5& I = params.I;
  const Vec5& l = params.l;
  const Vec5& d = params.d;
  // Mass beyond link i along the chain: sum_{k > i} m_k.  Links after the torso hang
  // on the hip, not on the torso tip, which is why a_3 = 0 removes l_3 from them.
  Vec5 beyond = Vec5::Zero();
  for (int i = kNumLinks - 2; i >= 0; --i)
    beyond[i] = beyond[i + 1] + m[i + 1];
  for (int i = 0; i < kNumLinks; ++i) {
    const double ai = kChain[i];
    model.P(i, i) = I[i] + m[i] * d[i] * d[i] + ai * beyond[i] * l[i] * l[i];
    for (int j = i + 1; j < kNumLinks; ++j) {
      const double aj = kChain[j];
      model.P(i, j) = ai * m[j] * d[j] * l[i] + ai * aj * beyond[j] * l[i] * l[j];
      model.P(j, i) = model.P(i, j);
    }
    model.gc[i] = (m[i] * d[i] + ai * beyond[i] * l[i]) * params.g;
  }
  return model;
}

} // namespace bipedmc
