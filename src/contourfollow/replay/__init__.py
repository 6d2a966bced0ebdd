"""Open-loop replay of laser logs and bags through the controller."""
