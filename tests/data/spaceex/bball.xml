<?xml version="1.0" encoding="UTF-8"?>
<!-- hyauto's own fixture: the bouncing ball of bball_nondet without its disturbances -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="ball_template">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="g" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="c" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="eps" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="hop" type="label" local="false" />
    <location id="1" name="always">
      <invariant>x &gt;= 0</invariant>
      <flow>x' == v &amp; v' == -g</flow>
    </location>
    <transition source="1" target="1">
      <label>hop</label>
      <guard>x &lt;= eps &amp; v &lt; 0</guard>
      <assignment>v := -c*v</assignment>
    </transition>
  </component>
  <component id="system">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />
    <param name="hop" type="label" local="false" />
    <bind component="ball_template" as="ball">
      <map key="x">x</map>
      <map key="v">v</map>
      <map key="g">1</map>
      <map key="c">0.75</map>
      <map key="eps">0</map>
      <map key="hop">hop</map>
    </bind>
  </component>
</sspaceex>
