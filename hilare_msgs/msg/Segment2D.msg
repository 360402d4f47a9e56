# A line segment of an obstacle, in the frame of the enclosing message.
float64 x1
float64 y1
float64 x2
float64 y2
float64 distance                  # distance from the robot's reference point [m]
string label                      # e.g. the robot side for sonar segments ("front", "left"...)
