#!/bin/sh
# Writes a scene whose script walks back and forth for about $1 minutes
# (for the memory test of the bake: memory must not grow with the script).
minutes=${1:-1}
legs=$((minutes * 10))  # a 9 m leg takes about 7.5 s
echo '<Scene><Character/><Static><Plane normal="0 1 0"/></Static><Script>'
i=0
while [ $i -lt $legs ]; do
  echo '<Walk to="0 0 9" speed="1.3"/><Walk to="0 0 0" speed="1.3"/>'
  i=$((i + 2))
done
echo '<Stop/></Script></Scene>'
