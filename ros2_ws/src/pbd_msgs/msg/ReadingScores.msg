# How sure the observer was of one object's attribute readings (Demonstration.scores).
string<=128 object_id            # a block_id or place_id of the demonstration's instances
string<=64[<=16] attributes      # bare attribute names ("size"): the ones read from pixels
float32[<=16] scores             # scores[i]: the probability, in [0, 1], that attributes[i]
                                 # has the value the instances give it
