# The values one feature may take in a demonstration (part of FeatureSchema).
string name
string[] values              # the allowed values, as Instance.values writes them; empty: any
                             # finite number
