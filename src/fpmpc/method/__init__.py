"""What FPMPC decides each control period: PMFs, the two stages, the horizon QP, the controller."""
