#include "legstiff/data.hpp"

namespace legstiff {

Data::Data(const Model& model)
    : model_tag(model),
      liMi(model.nbodies()),
      oMi(model.nbodies()),
      v(model.nbodies(), Vector6::Zero()),
      a(model.nbodies(), Vector6::Zero()),
      f(model.nbodies(), Vector6::Zero()),
      oYcrb(model.nbodies()),
      S(Matrix6X::Zero(6, model.nv())),
      J(Matrix6X::Zero(6, model.nv())),
      M(MatrixX::Zero(model.nv(), model.nv())),
      tau(VectorX::Zero(model.nv())),
      nle(VectorX::Zero(model.nv())),
      g(VectorX::Zero(model.nv())),
      oMf(model.frames().size()),
      frame_J(Matrix6X::Zero(6, model.nv())),
      frame_J3(Matrix3X::Zero(3, model.nv())),
      frame_bias(Vector6::Zero()),
      Jcom(Matrix3X::Zero(3, model.nv())),
      q_work(VectorX::Zero(model.nq())) {
  // Motion subspaces that do not depend on q are set once here.
  for (const Body& b : model.bodies()) {
    switch (b.joint_type) {
      case JointType::Revolute:
      case JointType::Continuous: S.col(b.idx_v).tail<3>() = b.axis; break;
      case JointType::Prismatic: S.col(b.idx_v).head<3>() = b.axis; break;
      case JointType::Planar: S.block<3, 2>(0, b.idx_v).setIdentity(); S(5, b.idx_v + 2) = 1.0; break;
      case JointType::FreeFlyer: S.middleCols<6>(b.idx_v).setIdentity(); break;
      case JointType::Fixed: break;
    }
  }
}

void check_data(const Model& model, const Data& data) { check_same_model(model, data.model_tag, "the Data"); }

}  // namespace legstiff
