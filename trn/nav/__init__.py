"""Navigation: the filter's motion and measurement models, the EKF, the Cramer-Rao bound."""
