# One named progress number of an SBC action (its "info": distances, angles, switching-function
# values, vertex abscissae...).
string name
float64 value                     # numbers; booleans as 1.0 / 0.0; NaN when `text` holds it
string text                       # string values (e.g. "laser" as a vertex source), else empty
