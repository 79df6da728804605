"""ArduPilot SITL flies the vehicle: the JSON physics bridge (bridge), the PWM -> controls
mapping through ArduPilot's swashplate geometry (mixing), its parameter files (parm) and the
SITL process with a MAVLink flight driver (sitl).  No ROS."""
