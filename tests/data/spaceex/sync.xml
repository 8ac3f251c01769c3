<?xml version="1.0" encoding="UTF-8"?>
<!-- hyauto's own fixture: a timer and a lamp that switch together on the label go -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="timer">
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="go" type="label" local="false" />
    <location id="1" name="wait">
      <invariant>t &lt;= 1</invariant>
      <flow>t' == 1</flow>
    </location>
    <location id="2" name="done">
      <flow>t' == 0</flow>
    </location>
    <transition source="1" target="2">
      <label>go</label>
      <guard>t &gt;= 1</guard>
      <assignment>t := 0</assignment>
    </transition>
  </component>
  <component id="lamp">
    <param name="b" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="go" type="label" local="false" />
    <location id="1" name="off">
      <flow>b' == 0</flow>
    </location>
    <location id="2" name="on">
      <flow>b' == 2</flow>
    </location>
    <transition source="1" target="2">
      <label>go</label>
    </transition>
  </component>
  <component id="net">
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="b" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="go" type="label" local="false" />
    <bind component="timer" as="tm"><map key="t">t</map><map key="go">go</map></bind>
    <bind component="lamp" as="lp"><map key="b">b</map><map key="go">go</map></bind>
  </component>
</sspaceex>
