"""The contour follower: parameters, perception, estimation, laws, supervisor."""
