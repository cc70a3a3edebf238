# rmarlctl arrives with the distributed service (status) and evaluation issues.
