"""What every environment class shares: the argument spec, action spaces and checks, observation
formats and rendering."""
